#include "grainflow/common/config.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "grainflow/common/error.h"

using namespace grainflow::config;
using grainflow::ConfigError;

namespace {

Schema test_schema() {
  Schema s;
  auto& fps = s.real("camera.fps", 1000.0, "Frame rate", "1/s");
  fps.min = 0;
  fps.min_exclusive = true;
  s.integer("facet.width", 32, "Facet width", "px").min = 4;
  s.choice("subpixel.method", "gaussian", {"gaussian", "parabolic"}, "Peak fit");
  s.required("images.pattern", Kind::string, "Image files");
  s.optional("roi.polygon", Kind::real_list, "Polygon", "px");
  s.boolean("output.csv", false, "CSV too");
  auto& rect = s.optional("roi.rect", Kind::real_list, "Rectangle", "px");
  rect.list_size = 4;
  s.real("top", 1.5, "A key without a section");
  return s;
}

std::string message_of(const std::string& toml, const std::vector<Override>& o = {}) {
  try {
    Config::resolve_text(test_schema(), toml, "run.toml", o);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("defaults, file values and command-line overrides resolve in that order", "[config]") {
  const auto c = Config::resolve_text(test_schema(),
                                      "[images]\npattern = 'a_%03d.tif'\n[camera]\nfps = 2000\n",
                                      "run.toml", {{"facet.width", "48", "--facet.width"}});
  CHECK(c.real("camera.fps") == 2000.0);  // an integer is accepted for a real key
  CHECK(c.integer("facet.width") == 48);
  CHECK(c.string("subpixel.method") == "gaussian");
  CHECK(c.string("images.pattern") == "a_%03d.tif");
  CHECK_FALSE(c.has("roi.polygon"));
  CHECK(c.origin("camera.fps").describe() == "run.toml:4");
  CHECK(c.origin("facet.width").describe() == "command line");
  CHECK(c.origin("subpixel.method").describe() == "default");
}

TEST_CASE("every kind of bad value is one message naming file, line and key", "[config]") {
  const std::string base = "[images]\npattern = 'x'\n";
  CHECK_THAT(message_of(base + "[camera]\nfsp = 3\n"),
             Catch::Contains("run.toml:4: unknown key 'camera.fsp' (did you mean 'camera.fps'?)"));
  CHECK_THAT(message_of(base + "[camera]\nfps = 'fast'\n"),
             Catch::Contains("run.toml:4: camera.fps: expected a number, got a string"));
  CHECK_THAT(message_of(base + "[camera]\nfps = -5.0\n"),
             Catch::Contains("run.toml:4: camera.fps = -5.0: must be greater than 0"));
  CHECK_THAT(message_of(base + "[camera]\nfps = nan\n"),
             Catch::Contains("must be a finite number"));
  CHECK_THAT(message_of(base + "[facet]\nwidth = 2.5\n"),
             Catch::Contains("run.toml:4: facet.width: expected an integer"));
  CHECK_THAT(message_of(base + "[subpixel]\nmethod = 'cubic'\n"),
             Catch::Contains("must be one of: gaussian, parabolic"));
  CHECK_THAT(message_of(base + "[roi]\nrect = [1, 2, 3]\n"),
             Catch::Contains("must have 4 numbers, not 3"));
  CHECK_THAT(message_of(base + "[output]\ncsv = 1\n"),
             Catch::Contains("expected a boolean (true or false), got an integer"));
  CHECK_THAT(message_of("[camera]\nfps = 10\n"),
             Catch::Contains("run.toml: missing required key 'images.pattern'"));
  CHECK_THAT(message_of("[camera\nfps = 10\n"), Catch::Contains("run.toml:1: invalid TOML"));
  CHECK_THAT(message_of(base, {{"camera.fps", "0", "--fps"}}),
             Catch::Contains("command line: --fps 0: must be greater than 0"));
  CHECK_THAT(message_of(base, {{"facet.width", "wide", "--facet.width"}}),
             Catch::Contains("--facet.width wide: expected an integer"));
  CHECK_THAT(message_of(base, {{"facet.widht", "3", "--facet.widht"}}),
             Catch::Contains("unknown key 'facet.widht' (did you mean 'facet.width'?)"));
}

TEST_CASE("lists and booleans parse from the command line", "[config]") {
  const auto c = Config::resolve_text(
      test_schema(), "", "",
      {{"images.pattern", "p", ""}, {"roi.polygon", "1, 2,3.5,4", ""}, {"output.csv", "true", ""}});
  CHECK(c.reals("roi.polygon") == std::vector<double>{1, 2, 3.5, 4});
  CHECK(c.boolean("output.csv"));
}

TEST_CASE("the resolved configuration round-trips through its TOML text", "[config]") {
  const auto c = Config::resolve_text(
      test_schema(),
      "top = 0.1\n[images]\npattern = \"a \\\"quoted\\\" name\"\n[roi]\nrect = [0, 0, 64.5, 64]\n",
      "run.toml");
  const std::string text = c.to_toml();
  CHECK_THAT(text, Catch::Contains("fps = 1000.0  # Frame rate [1/s]"));
  CHECK_THAT(text, Catch::Contains("# polygon = (not set)"));
  CHECK(text.find("top = 0.1") < text.find("[camera]"));  // bare keys before any table
  const auto again = Config::resolve_text(test_schema(), text, "resolved.toml");
  CHECK(again.real("top") == 0.1);
  CHECK(again.string("images.pattern") == "a \"quoted\" name");
  CHECK(again.reals("roi.rect") == std::vector<double>{0, 0, 64.5, 64});
  CHECK(again.to_toml() == text);
}

TEST_CASE("cross-key checks name the key and where it was set", "[config]") {
  const auto c = Config::resolve_text(
      test_schema(), "[images]\npattern = 'x'\n[facet]\nwidth = 600\n", "run.toml");
  try {
    c.fail("facet.width", "larger than the image (512 px)");
    FAIL("no exception");
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()) == "run.toml:4: facet.width = 600: larger than the image (512 px)");
  }
}

TEST_CASE("printing a configuration does not need the required keys", "[config]") {
  const auto c = Config::resolve_text(test_schema(), "", "", {}, false);
  CHECK_FALSE(c.has("images.pattern"));
  CHECK_THAT(c.to_toml(), Catch::Contains("# pattern = (required, not set)"));
}

namespace {

Schema rig_schema() {
  Schema wall;
  wall.required("points", Kind::real_list, "polyline", "m");
  wall.real("friction", 0.6, "Coulomb coefficient").min = 0.0;
  wall.optional("removed_at", Kind::real, "gate", "s");
  Schema s;
  s.real("rig.depth", 0.0, "a plain key beside the tables", "m");
  s.tables("rig.walls", std::move(wall), "walls of the rig");
  return s;
}

std::string rig_error(const std::string& toml, const std::vector<Override>& o = {}) {
  try {
    Config::resolve_text(rig_schema(), toml, "rig.toml", o);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("arrays of tables resolve each table against its own keys", "[config]") {
  const std::string toml =
      "[rig]\ndepth = 0.02\n\n[[rig.walls]]\npoints = [0, 1, 0, 0]\n\n"
      "[[rig.walls]]\npoints = [0, 0, 1, 0]\nfriction = 0.3\nremoved_at = 2\n";
  const Config c = Config::resolve_text(rig_schema(), toml, "rig.toml");
  const Tables& walls = c.tables("rig.walls");
  REQUIRE(walls.size() == 2);
  CHECK(walls[0]->reals("points") == std::vector<double>{0, 1, 0, 0});
  CHECK(walls[0]->real("friction") == 0.6);
  CHECK_FALSE(walls[0]->has("removed_at"));
  CHECK(walls[1]->real("friction") == 0.3);
  CHECK(walls[1]->origin("friction").line == 9);
  CHECK(walls[1]->label() == "rig.walls[2]");
  // A cross-key check on a table names its place.
  try {
    walls[1]->fail("points", "crosses another wall");
    FAIL("no exception");
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()) ==
          "rig.toml:8: rig.walls[2].points = [0.0, 0.0, 1.0, 0.0]: crosses another wall");
  }
  // Round trip through the resolved text, and the difference of a table's key.
  const Config again = Config::resolve_text(rig_schema(), c.to_toml(), "resolved.toml");
  CHECK(again.to_toml() == c.to_toml());
  CHECK_FALSE(first_difference(c, again, [](const std::string&) { return true; }));
  const Config other = Config::resolve_text(
      rig_schema(), "[[rig.walls]]\npoints = [0, 1, 0, 0]\n", "other.toml");
  const auto d = first_difference(c, other, [](const std::string&) { return true; });
  REQUIRE(d);
  CHECK(d->key == "rig.depth");
  CHECK(Config::resolve_text(rig_schema(), "", "").tables("rig.walls").empty());
}

TEST_CASE("bad tables name the table and the key", "[config]") {
  CHECK_THAT(rig_error("[[rig.walls]]\nfriction = 0.3\n"),
             Catch::Contains("rig.walls[1]") && Catch::Contains("points"));
  CHECK_THAT(rig_error("[[rig.walls]]\npoints = [0, 1]\nfrction = 0.3\n"),
             Catch::Contains("rig.toml:3") && Catch::Contains("rig.walls[1].frction") &&
                 Catch::Contains("friction"));
  CHECK_THAT(rig_error("[[rig.walls]]\npoints = [0, 1]\nfriction = -1\n"),
             Catch::Contains("rig.walls[1].friction"));
  CHECK_THAT(rig_error("[rig]\nwalls = [1, 2]\n"), Catch::Contains("array of tables"));
  CHECK_THAT(rig_error("", {{"rig.walls", "[1]", "--rig.walls"}}),
             Catch::Contains("--rig.walls") && Catch::Contains("configuration file"));
}
