// The whole chain through the program on a tiny column collapse: simulate -> render ->
// correlate -> compare, and the comparison's clear errors for inputs that do not fit.

#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "grainflow/common/h5.h"
#include "grainflow/compare/series_plot.h"
#include "run_program.h"
#include "xdmf_check.h"

namespace fs = std::filesystem;
using grainflow::test::run_grainflow;

TEST_CASE("simulate, render, correlate and compare a small column collapse", "[pipeline]") {
  const fs::path dir =
      fs::temp_directory_path() / ("grainflow_pipeline_test_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string d = "'";  // appended: "'" + std::string&& trips GCC 12's -Wrestrict
  d += dir.string();
  d += "/";
  auto r = run_grainflow(
      "simulate -q --scenario.type column_collapse --column.width 0.04 --column.height 0.03 "
      "--column.floor_length 0.12 --material.density 1540 --material.bulk_modulus 15e6 "
      "--material.shear_modulus 7e6 --material.friction_angle 30 --particles.spacing 0.002 "
      "--material.stiffness_scale 0.01 --time.end 0.03 --output.snapshot_interval 0.005 "
      "--output.file " +
      d + "sim.h5'");
  REQUIRE(r.exit_code == 0);
  // 0.25 mm/px: the 40 x 30 mm column is 160 x 120 px, its foot at pixel (8, 124).
  const std::string camera = " --scale 0.25 --camera.origin 8,124 --fps 1000 ";
  r = run_grainflow("render -q " + d + "sim.h5' --camera.width 192 --camera.height 128" + camera +
                    "--time.start 0.01 -n 6 -o " + d + "f_%02d.png' --truth " + d + "truth.h5'");
  REQUIRE(r.exit_code == 0);
  CHECK(fs::exists(dir / "f_05.png"));
  r = run_grainflow("correlate -q --images " + d + "f_%02d.png' --facet 24 --step 12" + camera +
                    "--camera.y_axis up --camera.start_time 0.01 --csv -o " + d + "dic.h5'");
  REQUIRE(r.exit_code == 0);
  r = run_grainflow("compare -q --dic " + d + "dic.h5' --sph " + d + "sim.h5' -o " + d +
                    "cmp.h5' --maps " + d + "maps' --profiles.lines 20,60,170,60");
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("compared 5 stages"));
  CHECK(fs::exists(dir / "cmp.json"));
  CHECK(fs::exists(dir / "cmp.xmf"));
  // 5 stages: geometry, 3 vectors, both; 7 snapshots: geometry, velocity and 6 scalars,
  // and the walls' cells, geometry, velocity and wall index.
  CHECK(grainflow::test::check_xdmf_file(dir / "cmp.xmf") == 5 * 5);
  CHECK(grainflow::test::check_xdmf_file(dir / "sim.xmf") == 7 * (8 + 4));
  CHECK(grainflow::test::check_xdmf_file(dir / "dic.xmf") == 5 * 13);
  CHECK(fs::exists(dir / "maps" / "stage_0004.png"));

  auto file = grainflow::h5::open_grainflow_file(dir / "cmp.h5", "compare");
  const auto vy = grainflow::h5::read_dataset<double>(file.id(), "/metrics/vy");
  REQUIRE(vy.dims == std::vector<hsize_t>{5, 8});
  for (std::size_t s = 0; s < 5; ++s) {
    const double coverage = vy.data[s * 8 + 1], rmse = vy.data[s * 8 + 3];
    const double within = vy.data[s * 8 + 7];
    INFO("stage " << s << ": coverage " << coverage << ", vy rmse " << rmse << " m/s, " << within
                  << " within 2 sigma");
    CHECK(within >= 0);  // the DIC gives its uncertainty: defined
    CHECK(within <= 1);
    CHECK(coverage > 0.5);  // most of the image is the column
    CHECK(rmse < 0.02);     // against falls of up to ~0.2 m/s
  }
  // The same frames tracked (correlate --mode lagrangian) and compared on the moving
  // facets: each stage's chord velocity at the facets' mid-positions and mid-time.
  r = run_grainflow("correlate -q --mode lagrangian --images " + d + "f_%02d.png' --facet 24 " +
                    "--step 12" + camera + "--camera.y_axis up --camera.start_time 0.01 -o " + d +
                    "track.h5'");
  REQUIRE(r.exit_code == 0);
  r = run_grainflow("compare -q --dic " + d + "track.h5' --sph " + d + "sim.h5' -o " + d +
                    "cmp_track.h5'");
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("compared 5 stages"));
  CHECK(grainflow::test::check_xdmf_file(dir / "cmp_track.xmf") == 5 * 5);
  {
    auto tracked = grainflow::h5::open_grainflow_file(dir / "cmp_track.h5", "compare");
    const auto tvy = grainflow::h5::read_dataset<double>(tracked.id(), "/metrics/vy");
    REQUIRE(tvy.dims == std::vector<hsize_t>{5, 8});
    for (std::size_t s = 0; s < 5; ++s) {
      const double coverage = tvy.data[s * 8 + 1], rmse = tvy.data[s * 8 + 3];
      const double within = tvy.data[s * 8 + 7];
      INFO("tracked stage " << s + 1 << ": coverage " << coverage << ", vy rmse " << rmse
                            << " m/s, " << within << " within 2 sigma");
      CHECK(coverage > 0.9);
      // 0.0038-0.0083 m/s measured, the Eulerian grid's 0.0042-0.0083, against falls of up
      // to ~0.2 m/s.
      CHECK(rmse < 0.012);
      CHECK(within > 0.5);
    }
  }
  r = run_grainflow("compare -q --dic " + d + "track.h5' --sph " + d + "sim.h5' -o " + d +
                    "cmp_track2.h5' --maps " + d + "track_maps'");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("output.maps: not available") &&
                           Catch::Contains("a Lagrangian result"));
  CHECK_FALSE(fs::exists(dir / "cmp_track2.h5"));

  const auto profile = grainflow::h5::dataset_dims(file.id(), "/profiles/line0/dic_speed");
  CHECK(profile == std::vector<hsize_t>{5, 101});
  // The profile as plot draws it: distance along the line (150 px at 0.25 mm/px), the
  // measured and the simulated speed agreeing where both cover it; a line the file lacks
  // is named.
  CHECK(grainflow::h5::read_real_attribute(file.id(), "metres_per_px") == Approx(0.25e-3));
  const auto line = grainflow::compare::read_profile_series(dir / "cmp.h5", "line0", 4);
  REQUIRE(line.columns.series.size() == 2);
  CHECK(line.stages == 5);
  CHECK(line.columns.x_unit == "mm");
  CHECK(line.columns.series[0].x.back() == Approx(37.5));
  double sum = 0.0;
  int both = 0;
  for (std::size_t k = 0; k < 101; ++k) {
    const double measured = line.columns.series[0].y[k], simulated = line.columns.series[1].y[k];
    if (std::isfinite(measured) && std::isfinite(simulated)) {
      sum += std::abs(measured - simulated);
      ++both;
    }
  }
  INFO(both << " samples covered, mean |DIC - SPH| " << sum / std::max(both, 1) << " m/s");
  CHECK(both > 20);
  CHECK(sum / both < 0.02);
  r = run_grainflow("plot " + d + "cmp.h5' --profile line0 --stage 4 -o " + d + "profile.png'");
  CHECK(r.exit_code == 0);
  CHECK(fs::file_size(dir / "profile.png") > 1000);
  r = run_grainflow("plot " + d + "cmp.h5' --profile line9 -o " + d + "profile9.png'");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("its lines: line0") != std::string::npos);
  CHECK(!fs::exists(dir / "profile9.png"));

  // The same measurement read as another tool's files: the --csv pair files, their
  // displacements u, v [px] in image axes over one frame interval, the run's camera given
  // on the command line. The metrics are the DIC file's to the CSV's rounding (1e-6 px).
  r = run_grainflow("compare -q --dic " + d + "dic_pair_%04d.csv' --dic.columns x,y,u,v " +
                    "--dic.y_axis down --dic.scale 0.25 --dic.fps 1000 --dic.window 24 " +
                    "--dic.interval 0.001 --dic.start_time 0.0105 --align.origin 8,124 " +
                    "--align.y_axis up --sph " + d + "sim.h5' -o " + d + "cmp_csv.h5'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  {
    auto csv_file = grainflow::h5::open_grainflow_file(dir / "cmp_csv.h5", "compare");
    for (const char* component : {"/metrics/vx", "/metrics/vy", "/metrics/speed"}) {
      const auto a = grainflow::h5::read_dataset<double>(file.id(), component);
      const auto b = grainflow::h5::read_dataset<double>(csv_file.id(), component);
      REQUIRE(a.dims == b.dims);
      for (std::size_t s = 0; s < 5; ++s) {
        INFO(component << ", stage " << s);
        CHECK(b.data[s * 8] == a.data[s * 8]);                               // count
        CHECK(b.data[s * 8 + 2] == Approx(a.data[s * 8 + 2]).margin(1e-6));  // bias
        CHECK(b.data[s * 8 + 3] == Approx(a.data[s * 8 + 3]).margin(1e-6));  // RMSE
        // The CSV's sigma_u, sigma_v: the same share within 2 sigma but for a facet whose
        // difference lies within the CSV's rounding of 2 sigma.
        CHECK(b.data[s * 8 + 7] == Approx(a.data[s * 8 + 7]).margin(0.02));
      }
    }
    const auto a = grainflow::h5::read_dataset<double>(file.id(), "/metrics/vy");
    const auto b = grainflow::h5::read_dataset<double>(csv_file.id(), "/metrics/vy");
    std::printf("DIC file vs its CSV pair files, stage 2: vy RMSE %.9f vs %.9f m/s\n",
                a.data[2 * 8 + 3], b.data[2 * 8 + 3]);
  }
  // The same measurement on a stage clock that runs twice as fast as the simulation's
  // (every time scaled by 2, the frame rate by 1/2), put back by align.time_rate 0.5: the
  // same stages, the same metrics.
  r = run_grainflow("compare -q --dic " + d + "dic_pair_%04d.csv' --dic.columns x,y,u,v " +
                    "--dic.y_axis down --dic.scale 0.25 --dic.fps 500 --dic.window 24 " +
                    "--dic.interval 0.002 --dic.start_time 0.021 --align.origin 8,124 " +
                    "--align.y_axis up --align.time_rate 0.5 --sph " + d + "sim.h5' -o " + d +
                    "cmp_rate.h5'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  {
    auto csv_file = grainflow::h5::open_grainflow_file(dir / "cmp_csv.h5", "compare");
    auto rate_file = grainflow::h5::open_grainflow_file(dir / "cmp_rate.h5", "compare");
    const auto t = grainflow::h5::read_dataset<double>(csv_file.id(), "/stages/sim_time");
    const auto t_rate = grainflow::h5::read_dataset<double>(rate_file.id(), "/stages/sim_time");
    REQUIRE(t.data.size() == t_rate.data.size());
    for (std::size_t s = 0; s < t.data.size(); ++s)
      CHECK(t_rate.data[s] == Approx(t.data[s]).epsilon(1e-12));
    for (const char* component : {"/metrics/vx", "/metrics/vy", "/metrics/speed"}) {
      const auto a = grainflow::h5::read_dataset<double>(csv_file.id(), component);
      const auto b = grainflow::h5::read_dataset<double>(rate_file.id(), component);
      REQUIRE(a.dims == b.dims);
      for (std::size_t k = 0; k < a.data.size(); ++k) {
        INFO(component << ", entry " << k);
        if (std::isnan(a.data[k]))
          CHECK(std::isnan(b.data[k]));
        else
          CHECK(b.data[k] == Approx(a.data[k]).epsilon(1e-9).margin(1e-12));
      }
    }
  }
  for (const char* rate : {"0", "-2", "nan"}) {
    r = run_grainflow("compare --dic " + d + "dic.h5' --sph " + d + "sim.h5' -o " + d +
                      "bad_rate.h5' --align.time_rate " + rate);
    INFO(r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("align.time_rate"));
    CHECK(!fs::exists(dir / "bad_rate.h5"));
  }
  // The same alignment from four control points (pixel, simulation position) of the
  // mapping above, y direction found by the fit: the same metrics; with align.origin as
  // well, code 2 naming both.
  const std::string csv_input = "compare --dic " + d + "dic_pair_%04d.csv' --dic.columns x,y,u,v " +
                                "--dic.y_axis down --dic.scale 0.25 --dic.fps 1000 " +
                                "--dic.window 24 --dic.interval 0.001 --dic.start_time 0.0105 " +
                                "--sph " + d + "sim.h5' ";
  const std::string points = "--align.points 8,124,0,0,48,124,0.01,0,8,84,0,0.01,88,64,0.02,0.015 ";
  r = run_grainflow(csv_input + points + "-o " + d + "cmp_points.h5'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("alignment from 4 control points: 0.25 mm/px, origin "
                                       "(8.00, 124.00) px, rotation 0.000 deg, y up; residual "
                                       "RMS 0.000 px"));
  {
    auto csv_file = grainflow::h5::open_grainflow_file(dir / "cmp_csv.h5", "compare");
    auto points_file = grainflow::h5::open_grainflow_file(dir / "cmp_points.h5", "compare");
    const auto a = grainflow::h5::read_dataset<double>(csv_file.id(), "/metrics/vy");
    const auto b = grainflow::h5::read_dataset<double>(points_file.id(), "/metrics/vy");
    REQUIRE(a.dims == b.dims);
    for (std::size_t k = 0; k < a.data.size(); ++k) {
      if (std::isnan(a.data[k]))
        CHECK(std::isnan(b.data[k]));
      else
        CHECK(b.data[k] == Approx(a.data[k]).epsilon(1e-9).margin(1e-12));
    }
  }
  // The affine model on the same points: scales, shear and rotation of the similarity,
  // the same metrics to the fit's rounding; on points along one line, code 3 naming the key.
  r = run_grainflow(csv_input + points + "--align.model affine -o " + d + "cmp_affine.h5'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("alignment from 4 control points (affine): x 0.25 mm/px, "
                                       "y 0.25 mm/px, shear 0.0000, origin (8.00, 124.00) px, "
                                       "rotation 0.000 deg, y up; residual RMS 0.000 px"));
  {
    auto points_file = grainflow::h5::open_grainflow_file(dir / "cmp_points.h5", "compare");
    auto affine_file = grainflow::h5::open_grainflow_file(dir / "cmp_affine.h5", "compare");
    for (const char* component : {"/metrics/vx", "/metrics/vy", "/metrics/speed"}) {
      const auto a = grainflow::h5::read_dataset<double>(points_file.id(), component);
      const auto b = grainflow::h5::read_dataset<double>(affine_file.id(), component);
      REQUIRE(a.dims == b.dims);
      for (std::size_t k = 0; k < a.data.size(); ++k) {
        INFO(component << ", entry " << k);
        if (std::isnan(a.data[k]))
          CHECK(std::isnan(b.data[k]));
        else
          CHECK(b.data[k] == Approx(a.data[k]).epsilon(1e-6).margin(1e-9));
      }
    }
  }
  r = run_grainflow(csv_input + "--align.model affine --align.points " +
                    "8,124,0,0,48,124,0.01,0,88,124,0.02,0 -o " + d + "cmp_line.h5'");
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.output, Catch::Contains("align.points (align.model affine)") &&
                           Catch::Contains("lie on one line"));
  CHECK(!fs::exists(dir / "cmp_line.h5"));
  r = run_grainflow(csv_input + points + "--align.origin 8,124 -o " + d + "cmp_both.h5'");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("align.origin and align.points"));
  CHECK(!fs::exists(dir / "cmp_both.h5"));

  // A region mask: the grid's left part only (x < 60 px), then one too small for the grid.
  {
    cv::Mat mask(400, 400, CV_8U, cv::Scalar(0));
    mask(cv::Rect(0, 0, 60, 400)).setTo(255);
    REQUIRE(cv::imwrite((dir / "left.png").string(), mask));
    REQUIRE(cv::imwrite((dir / "small.png").string(), mask(cv::Rect(0, 0, 20, 20))));
  }
  r = run_grainflow(csv_input + points + "--region.mask " + d + "left.png' -o " + d +
                    "cmp_left.h5'");
  REQUIRE(r.exit_code == 0);
  {
    auto all_file = grainflow::h5::open_grainflow_file(dir / "cmp_points.h5", "compare");
    auto left_file = grainflow::h5::open_grainflow_file(dir / "cmp_left.h5", "compare");
    const auto all = grainflow::h5::read_dataset<double>(all_file.id(), "/metrics/vy");
    const auto left = grainflow::h5::read_dataset<double>(left_file.id(), "/metrics/vy");
    const auto x = grainflow::h5::read_dataset<double>(left_file.id(), "/grid/x");
    const auto compared = grainflow::h5::read_dataset<std::uint8_t>(left_file.id(), "/fields/both");
    for (std::size_t s = 0; s < 5; ++s) {
      INFO("stage " << s);
      CHECK(left.data[s * 8] > 0);
      CHECK(left.data[s * 8] < all.data[s * 8]);  // fewer points compared
    }
    for (std::size_t i = 0; i < compared.data.size(); ++i)
      CHECK((!compared.data[i] || x.data[i % x.data.size()] < 60));
  }
  r = run_grainflow(csv_input + points + "--region.mask " + d + "small.png' -o " + d +
                    "cmp_small.h5'");
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.output, Catch::Contains("small.png' is 20 x 20 px and does not reach"));
  CHECK(!fs::exists(dir / "cmp_small.h5"));

  // Named regions with metrics of their own: a mask and rectangles in metres. "left" is
  // the --region.mask run's comparison, "all" (a box around everything) the whole one's,
  // to the bit; bad boxes and names are code 2 naming the key and the entry.
  r = run_grainflow(csv_input + points + "--region.masks left=" + d + "left.png' " +
                    "--region.boxes all=-1,-1,1,1,foot=0,0,0.02,0.01 -o " + d + "cmp_regions.h5'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  {
    auto regions = grainflow::h5::open_grainflow_file(dir / "cmp_regions.h5", "compare");
    const auto same = [&](const fs::path& other, const std::string& region) {
      auto other_file = grainflow::h5::open_grainflow_file(other, "compare");
      for (const char* component : {"vx", "vy", "speed"}) {
        const auto a = grainflow::h5::read_dataset<double>(other_file.id(),
                                                           std::string("/metrics/") + component);
        const auto b = grainflow::h5::read_dataset<double>(regions.id(),
                                                           "/regions/" + region + "/" + component);
        REQUIRE(a.dims == b.dims);
        for (std::size_t k = 0; k < a.data.size(); ++k) {
          INFO(region << " " << component << ", entry " << k);
          CHECK(((std::isnan(a.data[k]) && std::isnan(b.data[k])) || a.data[k] == b.data[k]));
        }
      }
    };
    same(dir / "cmp_left.h5", "left");
    same(dir / "cmp_points.h5", "all");
    const auto all = grainflow::h5::read_dataset<double>(regions.id(), "/metrics/vy");
    const auto foot = grainflow::h5::read_dataset<double>(regions.id(), "/regions/foot/vy");
    for (std::size_t s = 0; s < 5; ++s) {
      INFO("stage " << s);
      CHECK(foot.data[s * 8] > 0);
      CHECK(foot.data[s * 8] < all.data[s * 8]);
    }
    std::printf("region foot, stage 4: %g points, vy RMSE %.6f m/s (all: %g, %.6f m/s)\n",
                foot.data[4 * 8], foot.data[4 * 8 + 3], all.data[4 * 8], all.data[4 * 8 + 3]);
    std::ifstream json(dir / "cmp_regions.json");
    const std::string text((std::istreambuf_iterator<char>(json)), {});
    CHECK_THAT(text, Catch::Contains("\"regions\": {\"left\": {\"vx\": {\"count\": "));
  }
  for (const auto& [boxes, message] : std::vector<std::pair<std::string, std::string>>{
           {"foot=0,0,-0.01,0.01", "'foot=0,0,-0.01,0.01': needs x0 < x1 and y0 < y1"},
           {"a=0,0,1,1,a=0,0,2,2", "region 'a' is given twice"},
           {"far=1,1,2,2", "'far=1,1,2,2': no grid point lies in it"},
           {"0,0,1,1", "'0,0,1,1': expected name=x0,y0,x1,y1"},
           {"short=0,0,1", "'short=0,0,1': expected name=x0,y0,x1,y1"}}) {
    r = run_grainflow(csv_input + points + "--region.boxes " + boxes + " -o " + d + "bad_box.h5'");
    INFO(boxes << ": " << r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains("region.boxes") && Catch::Contains(message));
    CHECK(!fs::exists(dir / "bad_box.h5"));
  }

  // The output's axes: the simulation's (y up) by default, the camera's (y down) with
  // --output.axes image, each dataset saying which. The camera is square on to the rig,
  // so x is the same, y changes sign, and the speed and every RMSE stay; with a rotation
  // the components mix, and the speed still stays.
  r = run_grainflow("compare -q --dic " + d + "dic.h5' --sph " + d + "sim.h5' -o " + d +
                    "cmp_image.h5' --output.axes image");
  REQUIRE(r.exit_code == 0);
  {
    auto physical = grainflow::h5::open_grainflow_file(dir / "cmp.h5", "compare");
    auto image = grainflow::h5::open_grainflow_file(dir / "cmp_image.h5", "compare");
    CHECK(grainflow::h5::read_string_attribute(physical.id(), "axes") == "physical");
    CHECK(grainflow::h5::read_string_attribute(image.id(), "axes") == "image");
    for (const char* path : {"/fields/dic_vy", "/fields/sph_vx", "/metrics/vy"}) {
      const grainflow::h5::Handle a(H5Dopen2(physical.id(), path, H5P_DEFAULT));
      const grainflow::h5::Handle b(H5Dopen2(image.id(), path, H5P_DEFAULT));
      CHECK(grainflow::h5::read_string_attribute(a.get(), "axes") == "physical");
      CHECK(grainflow::h5::read_string_attribute(b.get(), "axes") == "image");
    }
    for (const char* name : {"dic_vx", "dic_vy", "sph_vx", "sph_vy", "diff_vy"}) {
      const std::string path = std::string("/fields/") + name;
      const auto a = grainflow::h5::read_dataset<float>(physical.id(), path);
      const auto b = grainflow::h5::read_dataset<float>(image.id(), path);
      const float sign = path.back() == 'y' ? -1.0f : 1.0f;
      std::size_t differ = 0;
      for (std::size_t i = 0; i < a.data.size(); ++i)
        differ += a.data[i] != sign * b.data[i];
      INFO(name);
      CHECK(differ == 0);
    }
    const auto a = grainflow::h5::read_dataset<double>(physical.id(), "/metrics/vy");
    const auto b = grainflow::h5::read_dataset<double>(image.id(), "/metrics/vy");
    for (std::size_t s = 0; s < 5; ++s) {
      INFO("stage " << s);
      CHECK(a.data[s * 8 + 2] == -b.data[s * 8 + 2]);  // bias
      CHECK(a.data[s * 8 + 3] == b.data[s * 8 + 3]);   // RMSE
      CHECK(a.data[s * 8 + 1] == b.data[s * 8 + 1]);   // coverage
    }
    // The facet centres in metres: 0.25 mm/px from the foot of the column at (8, 124) px.
    const auto x = grainflow::h5::read_dataset<double>(physical.id(), "/grid/x");
    const auto y = grainflow::h5::read_dataset<double>(physical.id(), "/grid/y");
    const auto xm = grainflow::h5::read_dataset<double>(physical.id(), "/grid/x_m");
    const auto ym = grainflow::h5::read_dataset<double>(physical.id(), "/grid/y_m");
    for (std::size_t i = 0; i < x.data.size(); ++i) {
      CHECK(xm.data[i] == Approx((x.data[i] - 8) * 0.25e-3).margin(1e-12));
      CHECK(ym.data[i] == Approx((124 - y.data[i]) * 0.25e-3).margin(1e-12));
    }
  }
  for (const char* axes : {"physical", "image"}) {
    r = run_grainflow("compare -q --dic " + d + "dic.h5' --sph " + d + "sim.h5' -o " + d +
                      "cmp_rot_" + axes + ".h5' --align.rotation 3 --output.axes " + axes);
    REQUIRE(r.exit_code == 0);
  }
  {
    auto physical = grainflow::h5::open_grainflow_file(dir / "cmp_rot_physical.h5", "compare");
    auto image = grainflow::h5::open_grainflow_file(dir / "cmp_rot_image.h5", "compare");
    const auto a = grainflow::h5::read_dataset<double>(physical.id(), "/metrics/speed");
    const auto b = grainflow::h5::read_dataset<double>(image.id(), "/metrics/speed");
    // The components mix: sin 3 deg of a fall of up to 0.2 m/s moves into x.
    const auto fx = grainflow::h5::read_dataset<float>(physical.id(), "/fields/dic_vx");
    const auto gx = grainflow::h5::read_dataset<float>(image.id(), "/fields/dic_vx");
    double largest = 0;
    for (std::size_t i = 0; i < fx.data.size(); ++i)
      largest = std::max(largest, static_cast<double>(std::abs(fx.data[i] - gx.data[i])));
    CHECK(largest > 1e-3);
    for (std::size_t s = 0; s < 5; ++s) {
      INFO("stage " << s);
      CHECK(a.data[s * 8] == b.data[s * 8]);
      CHECK(a.data[s * 8 + 3] == Approx(b.data[s * 8 + 3]).epsilon(1e-9));  // speed RMSE
    }
  }

  // Inputs that do not fit together: each a clear error with exit code 3.
  r = run_grainflow("compare --dic " + d + "dic.h5' --sph " + d + "sim.h5' -o " + d +
                    "bad.h5' --time-offset 1");
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.output, Catch::Contains("no time overlap"));
  r = run_grainflow("compare --dic " + d + "dic.h5' --sph " + d + "sim.h5' -o " + d +
                    "bad.h5' --align.origin 5000,5000");
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.output, Catch::Contains("no spatial overlap"));
  r = run_grainflow("compare --dic " + d + "sim.h5' --sph " + d + "dic.h5' -o " + d + "bad.h5'");
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.output, Catch::Contains("is a 'sph' file, expected a 'dic' file"));
  r = run_grainflow("render " + d + "dic.h5' -o " + d + "g_%02d.png'");
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.output, Catch::Contains("is a 'dic' file, expected a 'sph' file"));
  r = run_grainflow("render " + d + "sim.h5' --time.start 0.02 -n 50 -o " + d + "g_%02d.png'");
  CHECK(r.exit_code == 3);
  CHECK_THAT(r.output, Catch::Contains("the frames span"));
  CHECK_FALSE(fs::exists(dir / "bad.h5"));
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    CHECK(entry.path().string().find(".part") == std::string::npos);
  }
  fs::remove_all(dir);
}
