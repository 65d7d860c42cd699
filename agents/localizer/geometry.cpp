#include "geometry.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace coop::localizer {

namespace {
constexpr double kPi = 3.14159265358979323846;

Eigen::Matrix3d skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d m;
  m << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return m;
}
}  // namespace

double wrap_angle(double angle_rad) {
  double a = std::fmod(angle_rad + kPi, 2.0 * kPi);
  if (a < 0.0) {
    a += 2.0 * kPi;
  }
  return a - kPi;
}

Eigen::Matrix2d rotation_2d(double angle_rad) {
  const double c = std::cos(angle_rad);
  const double s = std::sin(angle_rad);
  Eigen::Matrix2d r;
  r << c, -s, s, c;
  return r;
}

std::optional<GroundPoint> back_project(double u_px, double v_px, const Intrinsics& intrinsics,
                                        const ViewGeometry& view, double min_down) {
  const Eigen::Vector3d d_c((u_px - intrinsics.cx_px) / intrinsics.fx_px,
                            (v_px - intrinsics.cy_px) / intrinsics.fy_px, 1.0);
  const Eigen::Vector3d d = view.R_WC * d_c;
  if (!(-d.z() >= min_down * d.norm()) || !(view.depth_m > 0.0)) {
    return std::nullopt;
  }
  // r_xy = g(d) = k d_xy with k = depth / (-d_z); G = dg/dd = k [I_2 | d_xy / (-d_z)].
  const double k = view.depth_m / -d.z();
  GroundPoint p;
  p.r_m = k * d;
  Eigen::Matrix<double, 2, 3> g;
  g.leftCols<2>() = k * Eigen::Matrix2d::Identity();
  g.col(2) = k * d.head<2>() / -d.z();

  Eigen::Matrix<double, 3, 2> dd_dpx;
  dd_dpx.col(0) = view.R_WC.col(0) / intrinsics.fx_px;
  dd_dpx.col(1) = view.R_WC.col(1) / intrinsics.fy_px;
  const Eigen::Matrix2d j_px = g * dd_dpx;
  // A world-frame rotation error dtheta turns d into d + dtheta x d = d - [d]x dtheta.
  const Eigen::Matrix<double, 2, 3> j_att = -g * skew(d);
  const Eigen::Vector2d j_depth = p.r_m.head<2>() / view.depth_m;

  const double s_px2 = view.pixel_sigma_px * view.pixel_sigma_px;
  const double s_att2 = view.attitude_sigma_rad * view.attitude_sigma_rad;
  const double s_h2 = view.depth_sigma_m * view.depth_sigma_m;
  p.covariance_m2 = s_px2 * j_px * j_px.transpose() + s_att2 * j_att * j_att.transpose() +
                    s_h2 * j_depth * j_depth.transpose();
  return p;
}

std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& r_m, const Intrinsics& intrinsics,
                                       const Eigen::Matrix3d& R_WC, double min_depth_m) {
  const Eigen::Vector3d p_c = R_WC.transpose() * r_m;
  if (!(p_c.z() > min_depth_m)) {
    return std::nullopt;
  }
  return Eigen::Vector2d(intrinsics.fx_px * p_c.x() / p_c.z() + intrinsics.cx_px,
                         intrinsics.fy_px * p_c.y() / p_c.z() + intrinsics.cy_px);
}

Registration register_trajectory(const std::vector<RegistrationSample>& samples,
                                 const std::optional<AnglePrior>& prior) {
  if (samples.size() < 2) {
    throw std::invalid_argument("register_trajectory: at least 2 samples");
  }
  Registration out;
  Eigen::Vector2d q_mean = Eigen::Vector2d::Zero();
  Eigen::Vector2d o_mean = Eigen::Vector2d::Zero();
  for (const RegistrationSample& s : samples) {
    out.weight_sum += s.weight;
    q_mean += s.weight * s.q_m;
    o_mean += s.weight * s.o_m;
  }
  q_mean /= out.weight_sum;
  o_mean /= out.weight_sum;

  // Sum of w |q~ - R(phi) o~|^2 = qq + oo - 2 (a cos phi + b sin phi), a = sum w q~.o~,
  // b = sum w o~ x q~ (centred samples).
  double qq = 0.0;
  double oo = 0.0;
  double a = 0.0;
  double b = 0.0;
  for (const RegistrationSample& s : samples) {
    const Eigen::Vector2d q = s.q_m - q_mean;
    const Eigen::Vector2d o = s.o_m - o_mean;
    qq += s.weight * q.squaredNorm();
    oo += s.weight * o.squaredNorm();
    a += s.weight * q.dot(o);
    b += s.weight * (o.x() * q.y() - o.y() * q.x());
  }
  const double rho = std::hypot(a, b);
  const double free_angle = std::atan2(b, a);
  const double n = static_cast<double>(samples.size());
  out.spread_m2 = oo / out.weight_sum;
  out.o_mean_m = o_mean;

  auto cost_at = [&](double phi) {
    double c = qq + oo - 2.0 * (a * std::cos(phi) + b * std::sin(phi));
    if (prior) {
      const double e = wrap_angle(phi - prior->angle_rad);
      c += e * e / prior->variance_rad2;
    }
    return c;
  };

  if (!prior) {
    out.angle_rad = free_angle;
    out.cost = std::max(0.0, qq + oo - 2.0 * rho);
    out.dof = static_cast<int>(2.0 * n) - 3;
    out.angle_variance_rad2 = rho > 1.0 / (kPi * kPi) ? 1.0 / rho : kPi * kPi;
  } else {
    // 1-D: J(phi) = C - 2 rho cos(phi - free) + wrap(phi - phi0)^2 / v0. Coarse grid (the
    // prior term is not smooth at phi0 + pi), then Newton from the best grid point.
    constexpr int kGrid = 72;
    double best = prior->angle_rad;
    double best_cost = cost_at(best);
    for (int i = 0; i < kGrid; ++i) {
      const double phi = -kPi + 2.0 * kPi * i / kGrid;
      const double c = cost_at(phi);
      if (c < best_cost) {
        best = phi;
        best_cost = c;
      }
    }
    for (int it = 0; it < 8; ++it) {
      const double e = wrap_angle(best - prior->angle_rad);
      const double d1 =
          2.0 * (a * std::sin(best) - b * std::cos(best)) + 2.0 * e / prior->variance_rad2;
      const double d2 =
          2.0 * (a * std::cos(best) + b * std::sin(best)) + 2.0 / prior->variance_rad2;
      if (!(d2 > 0.0)) {
        break;
      }
      const double next = best - d1 / d2;
      const double c = cost_at(next);
      if (!(c <= best_cost)) {
        break;
      }
      best = next;
      best_cost = c;
    }
    out.angle_rad = wrap_angle(best);
    out.cost = std::max(0.0, best_cost);
    out.dof = static_cast<int>(2.0 * n) - 2;
    const double curvature =
        2.0 * (a * std::cos(best) + b * std::sin(best)) + 2.0 / prior->variance_rad2;
    out.angle_variance_rad2 = curvature > 2.0 / (kPi * kPi) ? 2.0 / curvature : kPi * kPi;
  }
  out.translation_m = q_mean - rotation_2d(out.angle_rad) * o_mean;
  return out;
}

}  // namespace coop::localizer
