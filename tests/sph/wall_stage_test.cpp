// The wall stage (wall_stage.h), in 2-D and 3-D: the dummies of a fixed wall stay at rest,
// those of a moving wall are carried by its displacement to the bit, and place() reports a
// change of presence exactly once, on its first call and when a gate opens.
#include <Eigen/Core>
#include <catch2/catch.hpp>
#include <cstddef>
#include <vector>

#include "grainflow/sph/wall_stage.h"
#include "grainflow/sph/walls.h"
#include "grainflow/sph/walls3d.h"

using namespace grainflow::sph;

namespace {

// One pass of 20 mm at 0.1 m/s (5 m/s² up and down), starting at rest.
MotionPass shoe_pass() {
  MotionPass pass;
  pass.distance = 0.02;
  pass.speed = 0.1;
  pass.acceleration = 5.0;
  return pass;
}

}  // namespace

TEST_CASE("the 2-D wall stage moves a wall's dummies with it and opens a gate once") {
  const double dx = 0.002;
  std::vector<Wall> walls(3);
  walls[0].points = {{0.0, 0.0}, {0.1, 0.0}};    // a floor, fixed
  walls[1].points = {{0.0, 0.05}, {0.0, 0.01}};  // a wall moving to +x
  walls[1].motion.passes = {shoe_pass()};
  walls[2].points = {{0.1, 0.02}, {0.1, 0.05}};  // a gate, gone at 0.05 s
  walls[2].removed_at = 0.05;
  std::vector<WallPoint> points;
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const auto p = make_wall_points(walls[w], static_cast<int>(w), dx, 3);
    REQUIRE(!p.empty());
    points.insert(points.end(), p.begin(), p.end());
  }
  WallStage<2> stage;
  stage.assign(points, 1540.0);
  REQUIRE(stage.size() == points.size());
  CHECK(stage.rho[0] == 1540.0);
  CHECK(stage.place(walls, 0.0));  // the first placement
  CHECK_FALSE(stage.place(walls, 0.02));
  const Eigen::Vector2d d = wall_displacement(walls[1].motion, 0.02);
  CHECK(d.x() == Approx(0.001).epsilon(1e-12));  // 20 ms of 5 m/s², up to 0.1 m/s
  CHECK(d.y() == 0.0);
  CHECK(stage.wall_v[1].x() == Approx(0.1).epsilon(1e-12));
  CHECK(stage.wall_a[0].norm() == 0.0);
  std::size_t moved = 0;
  for (std::size_t k = 0; k < stage.size(); ++k) {
    const WallPoint& q = stage.points[k];
    const Eigen::Vector2d shift = q.wall == 1 ? d : Eigen::Vector2d::Zero();
    CHECK(stage.x[0][k] == q.x + shift.x());
    CHECK(stage.x[1][k] == q.y + shift.y());
    moved += q.wall == 1 ? 1 : 0;
  }
  CHECK(moved > 0);
  CHECK(stage.present == std::vector<std::uint8_t>{1, 1, 1});
  CHECK(stage.place(walls, 0.06));  // the gate opened
  CHECK(stage.present == std::vector<std::uint8_t>{1, 1, 0});
  CHECK_FALSE(stage.place(walls, 0.07));
}

TEST_CASE("the 3-D wall stage moves a solid's dummies and keeps a fixed one's at rest") {
  const double dx = 0.005;
  std::vector<Wall3> walls(2);
  walls[0].shape = Wall3::Shape::plane;  // a floor at y = 0
  walls[1].shape = Wall3::Shape::box;    // a plate inside the material, moving along z
  walls[1].min = {0.02, 0.02, 0.02};
  walls[1].max = {0.04, 0.03, 0.04};
  walls[1].material_inside = false;
  walls[1].motion.direction = Eigen::Vector3d::UnitZ();
  walls[1].motion.passes = {shoe_pass()};
  const Box3 domain{{0.0, -0.02, 0.0}, {0.06, 0.06, 0.06}};
  std::vector<WallPoint3> points;
  for (std::size_t w = 0; w < walls.size(); ++w) {
    const auto p = make_wall_points(walls[w], static_cast<int>(w), dx, 2, domain);
    REQUIRE(!p.empty());
    points.insert(points.end(), p.begin(), p.end());
  }
  WallStage<3> stage;
  stage.assign(points, 1000.0);
  CHECK(stage.place(walls, 0.0));
  CHECK_FALSE(stage.place(walls, 0.03));
  const Eigen::Vector3d d = wall_displacement(walls[1].motion, 0.03);
  CHECK(d.z() == Approx(0.002).epsilon(1e-12));  // 1 mm accelerating, 1 mm at 0.1 m/s
  CHECK(d.x() == 0.0);
  for (std::size_t k = 0; k < stage.size(); ++k) {
    const WallPoint3& q = stage.points[k];
    const Eigen::Vector3d shift = q.wall == 1 ? d : Eigen::Vector3d::Zero();
    CHECK(stage.x[0][k] == q.x + shift.x());
    CHECK(stage.x[1][k] == q.y + shift.y());
    CHECK(stage.x[2][k] == q.z + shift.z());
  }
  CHECK(stage.wall_v[0].norm() == 0.0);
  CHECK(stage.wall_v[1].z() == Approx(0.1).epsilon(1e-12));
  CHECK(stage.s.size() == 6);
}
