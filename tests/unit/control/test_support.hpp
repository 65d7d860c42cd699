// Shared helpers of the coop_control tests: seeded random scenes, an independent projection
// model for finite differences, and single-integrator robots for closed-loop runs.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "coop/control/camera.hpp"
#include "coop/control/controller.hpp"

namespace coop::control::test {

constexpr double kPi = 3.14159265358979323846;

class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  double uniform(double lo, double hi) { return std::uniform_real_distribution<>(lo, hi)(engine_); }
  Eigen::Vector2d uniform2(double lo, double hi) { return {uniform(lo, hi), uniform(lo, hi)}; }
  Eigen::Vector3d uniform3(double lo, double hi) {
    return {uniform(lo, hi), uniform(lo, hi), uniform(lo, hi)};
  }
  int integer(int lo, int hi) { return std::uniform_int_distribution<>(lo, hi)(engine_); }

 private:
  std::mt19937_64 engine_;
};

inline Eigen::Matrix3d rot_z(double psi) {
  return Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

/// Roll-pitch-yaw attitude (body -> world), R = Rz(yaw) Ry(pitch) Rx(roll).
inline Eigen::Matrix3d rpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

/// Absolute state of a scene: the controller only ever sees relative_positions() of it.
struct Scene {
  Eigen::Vector3d p_A = Eigen::Vector3d(0.0, 0.0, 2.0);
  Eigen::Matrix3d R_A = Eigen::Matrix3d::Identity();
  CameraExtrinsics camera;
  Vector3dList points;  ///< P_i = (x_i, h_G), world
};

inline Vector3dList relative_positions(const Scene& scene) {
  const Eigen::Vector3d p_c = camera_centre_world(scene.p_A, scene.R_A, scene.camera);
  Vector3dList r;
  for (const Eigen::Vector3d& p : scene.points) {
    r.push_back(p - p_c);
  }
  return r;
}

/// (sigma; gamma) computed from scratch (control.md 1.3 and 2), the truth for finite differences.
inline Eigen::Vector3d features(const Scene& scene) {
  const Eigen::Matrix3d R_WC = scene.R_A * scene.camera.R_BC;
  const Eigen::Vector3d p_c = scene.p_A + scene.R_A * scene.camera.t_BC_m;
  std::vector<Eigen::Vector2d> s;
  Eigen::Vector2d sigma = Eigen::Vector2d::Zero();
  for (const Eigen::Vector3d& p : scene.points) {
    const Eigen::Vector3d q = R_WC.transpose() * (p - p_c);
    s.emplace_back(q.x() / q.z(), q.y() / q.z());
    sigma += s.back();
  }
  sigma /= static_cast<double>(s.size());
  double gamma = 0.0;
  for (const Eigen::Vector2d& si : s) {
    gamma += (si - sigma).squaredNorm();
  }
  gamma /= static_cast<double>(s.size());
  return {sigma.x(), sigma.y(), gamma};
}

/// A random rotation within `max_angle_rad` of the identity.
inline Eigen::Matrix3d small_rotation(Random& random, double max_angle_rad) {
  const Eigen::Vector3d axis = random.uniform3(-1.0, 1.0).normalized();
  return Eigen::AngleAxisd(random.uniform(-max_angle_rad, max_angle_rad), axis).toRotationMatrix();
}

/// Random scene: UAV 1.5-3 m up, optionally tilted (roll, pitch up to 0.35 rad), any yaw,
/// optionally a perturbed camera mounting with an offset, and n ground points around the
/// optical axis, each at least 0.3 m in front of the camera.
inline Scene random_scene(Random& random, int n, bool tilted, bool camera_offset,
                          double spread_m = 0.7);

/// A fixed non-default mounting: tilted by about 0.2 rad and offset by a few centimetres.
inline CameraExtrinsics offset_camera() {
  CameraExtrinsics camera;
  camera.R_BC =
      Eigen::AngleAxisd(0.2, Eigen::Vector3d(1.0, -2.0, 0.5).normalized()) * default_R_BC();
  camera.t_BC_m = Eigen::Vector3d(0.05, -0.02, -0.03);
  return camera;
}

/// random_scene() with a given camera mounting.
inline Scene random_scene_with_camera(Random& random, int n, bool tilted,
                                      const CameraExtrinsics& camera, double spread_m = 0.7);

inline Scene random_scene(Random& random, int n, bool tilted, bool camera_offset, double spread_m) {
  CameraExtrinsics camera;
  if (camera_offset) {
    camera.R_BC = small_rotation(random, 0.3) * default_R_BC();
    camera.t_BC_m = random.uniform3(-0.1, 0.1);
  }
  return random_scene_with_camera(random, n, tilted, camera, spread_m);
}

inline Scene random_scene_with_camera(Random& random, int n, bool tilted,
                                      const CameraExtrinsics& camera, double spread_m) {
  Scene scene;
  scene.camera = camera;
  scene.p_A = Eigen::Vector3d(random.uniform(-1.0, 1.0), random.uniform(-1.0, 1.0),
                              random.uniform(1.5, 3.0));
  const double yaw = random.uniform(-kPi, kPi);
  scene.R_A =
      tilted ? rpy(random.uniform(-0.35, 0.35), random.uniform(-0.35, 0.35), yaw) : rot_z(yaw);
  const Eigen::Matrix3d R_WC = scene.R_A * scene.camera.R_BC;
  const Eigen::Vector3d p_c = camera_centre_world(scene.p_A, scene.R_A, scene.camera);
  const Eigen::Vector3d axis = R_WC.col(2);
  const Eigen::Vector3d centre = p_c + (-p_c.z() / axis.z()) * axis;
  while (static_cast<int>(scene.points.size()) < n) {
    const Eigen::Vector2d offset = random.uniform2(-spread_m, spread_m);
    const Eigen::Vector3d p(centre.x() + offset.x(), centre.y() + offset.y(), 0.0);
    if ((R_WC.transpose() * (p - p_c)).z() > 0.3) {
      scene.points.push_back(p);
    }
  }
  return scene;
}

/// StepInput for a scene (ids 0..N-1).
inline StepInput make_input(const Scene& scene) {
  StepInput input;
  input.r_world_m = relative_positions(scene);
  input.R_A = scene.R_A;
  for (std::size_t i = 0; i < scene.points.size(); ++i) {
    input.ugv_ids.push_back(static_cast<std::uint32_t>(i));
  }
  return input;
}

inline double relative_difference(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const double scale = std::max(a.norm(), b.norm());
  return scale > 0.0 ? (a - b).norm() / scale : 0.0;
}

/// Stacks (v_A; v_G1; ...; v_GN) of an output.
inline Eigen::VectorXd stacked_command(const StepOutput& out) {
  Eigen::VectorXd v(3 + 2 * static_cast<Eigen::Index>(out.ugvs.size()));
  v.head<3>() = out.v_A_m_s;
  for (std::size_t i = 0; i < out.ugvs.size(); ++i) {
    v.segment<2>(3 + 2 * static_cast<Eigen::Index>(i)) = out.ugvs[i].v_m_s;
  }
  return v;
}

/// True when the output is the safe command: every velocity exactly zero.
inline bool is_safe_command(const StepOutput& out) {
  bool zero = out.v_A_m_s.isZero(0.0) && out.v_A_primary_m_s.isZero(0.0) &&
              out.v_A_formation_m_s.isZero(0.0) && out.v_A_oa_m_s.isZero(0.0) &&
              out.v_A_nav_m_s.isZero(0.0);
  for (const UgvOutput& ugv : out.ugvs) {
    zero = zero && ugv.v_m_s.isZero(0.0) && ugv.v_primary_m_s.isZero(0.0) &&
           ugv.v_formation_m_s.isZero(0.0);
  }
  return zero;
}

}  // namespace coop::control::test
