#include "render/scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ductile {

using Eigen::Vector2f;

void SceneView::fit(const WireModel& m) {
  // working area: the travel range plus room for the wire to buckle down (and a little up)
  const double L = m.cfg.wire.length;
  const double wx0 = -0.08 * L, wx1 = std::max(1.0, m.cfg.gripper.travel_max) * L + 0.08 * L;
  const double wy0 = -0.55 * L, wy1 = 0.2 * L;
  const float w = max.x() - min.x(), h = max.y() - min.y();
  const float ppm = std::min(w / static_cast<float>(wx1 - wx0), h / static_cast<float>(wy1 - wy0)) * zoom;
  pixels_per_metre = ppm;
  const Vector2f c = 0.5f * (min + max) + pan;
  origin = {c.x() - ppm * static_cast<float>(0.5 * (wx0 + wx1)), c.y() + ppm * static_cast<float>(0.5 * (wy0 + wy1))};
}

void draw_scene(DrawList& dl, const FrameContent& f, const SceneView& v, const Theme& t) {
  const WireModel& m = *f.model;
  const WireState& s = *f.state;
  const int n = m.n;
  const double L = m.cfg.wire.length;
  // prismatic axis with travel limits
  const Vector2f a0 = v.to_px(m.cfg.gripper.travel_min * L - 0.03 * L, 0),
                 a1 = v.to_px(m.cfg.gripper.travel_max * L + 0.03 * L, 0);
  dl.line(a0, a1, 1.5f, t.axis);
  for (double lim : {m.cfg.gripper.travel_min * L, m.cfg.gripper.travel_max * L}) {
    const Vector2f p = v.to_px(lim, 0);
    dl.line({p.x(), p.y() - 10}, {p.x(), p.y() + 10}, 2.5f, t.limit);
  }
  // obstacles: pins, boxes, the table
  auto offset = [&](size_t k) {
    return k < f.obstacle_offsets.size() ? f.obstacle_offsets[k] : Eigen::Vector2d(Eigen::Vector2d::Zero());
  };
  for (size_t k = 0; k < m.obstacles.size(); ++k) {
    Obstacle o = m.obstacles[k];
    o.center += offset(k);
    const Vector2f c = v.to_px(o.center.x(), o.center.y());
    if (o.kind == Obstacle::Kind::Pin) {
      dl.circle_filled(c, std::max(2.0f, static_cast<float>(o.radius) * v.pixels_per_metre), t.obstacle, 32);
    } else if (o.kind == Obstacle::Kind::Box) {
      std::vector<Vector2f> poly;
      for (const Eigen::Vector2d& q : o.corners) poly.push_back(v.to_px(o.center.x() + q.x(), o.center.y() + q.y()));
      dl.convex_filled(poly, t.obstacle);
    } else {
      dl.rect_filled({v.min.x(), c.y()}, {v.max.x(), std::min(v.max.y(), c.y() + 12)}, t.obstacle);
    }
  }
  const float wire_w = std::max(3.0f, static_cast<float>(2 * m.cfg.wire.radius) * v.pixels_per_metre);
  auto ghost = [&](const Eigen::MatrixXd& w, Color c) {
    if (w.rows() < 2) return;
    std::vector<Vector2f> pts(w.rows());
    for (Eigen::Index i = 0; i < w.rows(); ++i) pts[i] = v.to_px(w(i, 0), w(i, 1));
    dl.polyline(pts, wire_w + 4, c);
  };
  ghost(f.goal_wire, t.goal);
  ghost(f.preview_wire, t.preview);
  // the wire, each node coloured by its joint's permanent bend (or curvature, or peak strain)
  std::vector<Vector2f> pts(n + 1);
  std::vector<Color> cols(n + 1);
  for (int i = 0; i <= n; ++i) {
    pts[i] = v.to_px(s.x[2 * i], s.x[2 * i + 1]);
    float amount;
    if (f.color_by == ColorBy::Curvature) {
      double th = 0;
      if (i > 0 && i < n) {
        const double ax = s.x[2 * i] - s.x[2 * i - 2], ay = s.x[2 * i + 1] - s.x[2 * i - 1];
        const double bx = s.x[2 * i + 2] - s.x[2 * i], by = s.x[2 * i + 3] - s.x[2 * i + 1];
        th = std::atan2(ax * by - ay * bx, ax * bx + ay * by);
      }
      amount = static_cast<float>(std::abs(th) / m.l / t.curvature_full);
    } else if (f.color_by == ColorBy::Strain) {
      amount = static_cast<float>(s.plastic[i].peak_strain / t.strain_full);
    } else {
      amount = static_cast<float>(std::abs(s.plastic[i].rest) / m.law(i).length / t.rest_curvature_full);
    }
    cols[i] = mix(t.wire, t.plastic, amount);
  }
  dl.polyline(pts, wire_w, t.wire, &cols);
  // grips: a block at each end, the moving one on its carriage
  for (int end = 0; end < 2; ++end) {
    const Vector2f p = pts[end ? n : 0];
    const float dir = end ? 1.0f : -1.0f;
    dl.rect_filled({std::min(p.x(), p.x() + dir * 26), p.y() - 9}, {std::max(p.x(), p.x() + dir * 26), p.y() + 9},
                   t.gripper);
    dl.circle_filled(p, 4.5f, Color{245, 245, 245, 255}, 16);
  }
  // contact: the wire's point nearest each touching obstacle, and the force on the obstacle
  for (size_t k = 0; k < m.obstacles.size() && k < s.contacts.size(); ++k) {
    if (s.contacts[k].pairs == 0) continue;
    const Eigen::Vector2d p = nearest_wire_point(m.obstacles[k], offset(k), s.x);
    const Vector2f q = v.to_px(p.x(), p.y());
    dl.circle_filled(q, 3.5f, t.contact, 12);
    const Eigen::Vector2d F = s.contacts[k].total();
    const float len = std::min(90.0f, static_cast<float>(F.norm()) * t.force_pixels_per_newton);
    if (len < 2) continue;
    const Vector2f dir(static_cast<float>(F.x() / F.norm()), static_cast<float>(-F.y() / F.norm()));
    const Vector2f tip = q + len * dir, side(-dir.y(), dir.x());
    dl.line(q, tip, 2.0f, t.contact);
    dl.convex_filled({tip, tip - 7 * dir + 4 * side, tip - 7 * dir - 4 * side}, t.contact);
  }
  if (m.angular) {
    // the moving grip's hinge axis, turned by its rotation motor (screen y points down)
    const float psi = static_cast<float>(s.grip_angle);
    const Vector2f p = pts[n];
    dl.line(p, {p.x() - 30 * std::cos(psi), p.y() + 30 * std::sin(psi)}, 3, t.gripper);
  }
  // scale bar: 10 mm
  const float bar = 0.01f * v.pixels_per_metre;
  const Vector2f b0{v.min.x() + 16, v.max.y() - 16};
  dl.line(b0, {b0.x() + bar, b0.y()}, 3, t.text);
  dl.line({b0.x(), b0.y() - 5}, {b0.x(), b0.y() + 5}, 2, t.text);
  dl.line({b0.x() + bar, b0.y() - 5}, {b0.x() + bar, b0.y() + 5}, 2, t.text);
  dl.text({b0.x() + bar + 8, b0.y() - 9}, "10 mm", t.text);
}

PlotArea draw_curvature_panel(DrawList& dl, const FrameContent& f, Vector2f min, Vector2f max) {
  PlotSpec p;
  p.title = "curvature per tracked point";
  p.y_label = "kappa";
  p.x_label = "tracked point";
  PlotSeries goal{"goal"}, cur{"current"};
  goal.color = {70, 170, 70, 255};
  cur.color = {40, 70, 160, 255};
  goal.markers = cur.markers = true;
  for (size_t i = 0; i < f.goal_kappa.size(); ++i) {
    goal.x.push_back(static_cast<double>(i + 1));
    goal.y.push_back(f.goal_kappa[i]);
  }
  for (size_t i = 0; i < f.kappa.size(); ++i) {
    cur.x.push_back(static_cast<double>(i + 1));
    cur.y.push_back(f.kappa[i]);
  }
  if (!goal.x.empty()) p.series.push_back(goal);
  p.series.push_back(cur);
  p.x_min = 0.5;
  p.x_max = std::max<double>(1.5, static_cast<double>(f.kappa.size()) + 0.5);
  return draw_plot(dl, p, min, max);
}

PlotArea draw_distance_panel(DrawList& dl, const FrameContent& f, Vector2f min, Vector2f max) {
  PlotSpec p;
  p.title = "distance to the goal";
  p.y_label = "L";
  p.x_label = "time (s)";
  PlotSeries d{"L"};
  d.color = {40, 70, 160, 255};
  for (size_t i = 0; i < f.distance_history.size(); ++i) {
    d.x.push_back((i + 1) * f.control_dt);
    d.y.push_back(f.distance_history[i]);
  }
  p.series.push_back(d);
  p.hlines.push_back({f.threshold, "threshold", Color{200, 60, 60, 255}});
  p.x_min = 0;
  p.x_max = std::max(1.0, d.x.empty() ? 1.0 : d.x.back());
  p.y_min = 0;
  p.legend = false;
  return draw_plot(dl, p, min, max);
}

std::string hud_text(const FrameContent& f) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "t %.2f s   step %ld   action %+.2f   force %.3f N   L %.4f   reward %+.3f   return %.2f", f.time,
                f.step, f.action, f.force, f.distance, f.reward, f.episode_return);
  std::string out = buf;
  if (f.state && !f.state->contacts.empty()) {
    double total = 0;
    for (const ContactForce& c : f.state->contacts) total += c.total().norm();
    std::snprintf(buf, sizeof buf, "   contact %.3f N", total);
    out += buf;
  }
  return out;
}

FrameContent frame_from_env(const WireEnv& env, const Eigen::MatrixXd& goal_wire, const std::vector<double>& history,
                            const StepResult* last, double action) {
  FrameContent f;
  f.model = &env.model();
  f.state = &env.state();
  for (size_t k = 0; k < env.model().obstacles.size(); ++k)
    f.obstacle_offsets.push_back(env.solver().obstacle_offset(static_cast<int>(k)));
  f.goal_wire = goal_wire;
  const int nk = env.config().task.tracked_points - 2;
  f.kappa.assign(env.observation().data(), env.observation().data() + nk);
  f.goal_kappa = env.goal();
  f.distance_history = history;
  const Config& c = env.config();
  f.control_dt = c.sim.dt * c.sim.action_repeat;
  f.threshold = c.task.threshold;
  f.time = env.steps() * f.control_dt;
  f.step = env.steps();
  f.action = action;
  f.force = env.observation()[nk];
  f.distance = env.distance();
  f.reward = last ? last->reward : 0.0;
  f.episode_return = env.episode_return();
  return f;
}

SceneView build_frame(DrawList& dl, const FrameContent& f, const Theme& t) {
  dl.background = t.background;
  const float W = static_cast<float>(dl.width()), H = static_cast<float>(dl.height());
  const float hud = dl.font() ? dl.font()->pixel_height() + 8 : 0;
  dl.text({8, 4}, hud_text(f), t.text);
  SceneView v;
  v.min = {0, hud};
  v.max = {W, hud + 0.58f * (H - hud)};
  v.fit(*f.model);
  draw_scene(dl, f, v, t);
  draw_curvature_panel(dl, f, {0, v.max.y()}, {0.5f * W, H});
  draw_distance_panel(dl, f, {0.5f * W, v.max.y()}, {W, H});
  return v;
}

}  // namespace ductile
