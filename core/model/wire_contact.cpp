// ductile — the wire solver's contact terms (the model is in contact.hpp, the solver in wire.cpp).
#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/model/wire.hpp"

namespace ductile {

using Eigen::Vector2d;

namespace {

// the pair's contact point on the wire at positions x, as the weights of its nodes (nodes()): the
// slip of the contact is sum_k w_k (x_k - x0_k), relative to the obstacle or, for self-contact,
// of the node relative to the segment it faces; and the unit normal from the obstacle (or the
// segment) to the wire point
void contact_frame(const ContactPair& p, const Eigen::VectorXd& x, double w[3], Vector2d& normal) {
  auto param = [](const Vector2d& q, const Vector2d& a, const Vector2d& b) {
    const Vector2d e = b - a;
    return std::clamp(e.squaredNorm() > 0 ? (q - a).dot(e) / e.squaredNorm() : 0.0, 0.0, 1.0);
  };
  Vector2d from, to;
  if (p.kind == ContactPair::Kind::PointSegment) {
    const Vector2d A = node(x, p.wire), B = node(x, p.wire + 1);
    const double t = param(p.a, A, B);
    w[0] = 1.0 - t, w[1] = t;
    from = p.a;
    to = A + t * (B - A);
  } else if (p.kind == ContactPair::Kind::NodeEdge) {
    w[0] = 1.0;
    to = node(x, p.wire);
    from = p.a + param(to, p.a, p.b) * (p.b - p.a);
  } else {
    const Vector2d A = node(x, p.segment), B = node(x, p.segment + 1);
    to = node(x, p.wire);
    const double t = param(to, A, B);
    w[0] = 1.0, w[1] = -(1.0 - t), w[2] = -t;
    from = A + t * (B - A);
  }
  normal = to - from;
  const double len = normal.norm();
  normal = len > 0 ? Vector2d(normal / len) : Vector2d(0, 1);
}

// the slip of a lagged pair's contact along its tangent, relative to the obstacle
template <class Lag>
double slip(const Lag& f, const Eigen::VectorXd& x, const Eigen::VectorXd& x0) {
  int nodes[3];
  const int m = f.pair.nodes(nodes);
  Vector2d du = Vector2d::Zero();
  for (int k = 0; k < m; ++k) du += f.w[k] * (node(x, nodes[k]) - node(x0, nodes[k]));
  return f.tangent.dot(du - f.shift);
}

// adds a pair's gradient g (scaled) and Hessian block H over its nodes' dofs to g and H
void add_pair_terms(const ContactPair& p, const Vector6d& g, const Matrix6d& H, Eigen::VectorXd& gout,
                    BandMatrix& Hout) {
  int nodes[3];
  const int m = p.nodes(nodes);
  int dof[6];
  for (int k = 0; k < m; ++k) dof[2 * k] = 2 * nodes[k], dof[2 * k + 1] = 2 * nodes[k] + 1;
  for (int r = 0; r < 2 * m; ++r) {
    gout[dof[r]] += g[r];
    for (int c = 0; c < 2 * m; ++c)
      if (dof[r] <= dof[c]) Hout.add(dof[r], dof[c], H(r, c));
  }
}

}  // namespace

void WireSolver::set_obstacle_offset(int k, const Eigen::Vector2d& offset) {
  if (k < 0 || k >= static_cast<int>(offsets_.size())) throw std::out_of_range("no obstacle " + std::to_string(k));
  if (world_.use_count() > 1) {  // copies of the solver keep theirs
    world_ = std::make_shared<ContactWorld>(m_.obstacles);
    for (int j = 0; j < static_cast<int>(offsets_.size()); ++j) world_->set_offset(j, offsets_[j]);
  }
  offsets_[k] = offset;
  world_->set_offset(k, offset);
}

void WireSolver::reset_obstacles() {
  for (size_t k = 0; k < offsets_.size(); ++k)
    if (offsets_[k] != Vector2d::Zero()) set_obstacle_offset(static_cast<int>(k), Vector2d::Zero());
  offsets_committed_ = offsets_;
}

// every primitive pair whose obstacle's fixture overlaps a wire segment's box at x (and, with dx,
// at every point of the straight path from x to x + dx), grown by the wire's radius and dhat
void WireSolver::gather_pairs(const Eigen::VectorXd& x, const Eigen::VectorXd* dx,
                              const std::vector<Eigen::Vector2d>* offsets) {
  const std::vector<Eigen::Vector2d>& at = offsets ? *offsets : offsets_;
  pairs_.clear();
  if (m_.self_contact) gather_self_pairs(x, dx);
  if (m_.obstacles.empty()) return;
  using clock = std::chrono::steady_clock;
  const auto t0 = profile_ ? clock::now() : clock::time_point{};
  const int n = m_.n;
  const double r = m_.cfg.wire.radius, reach = r + m_.barrier.dhat;
  auto bounds = [&](int i, Vector2d& lo, Vector2d& hi) {
    const Vector2d p = node(x, i);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    if (dx) {
      const Vector2d q = p + node(*dx, i);
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
  };
  const Vector2d big(1e300, 1e300), grow(reach, reach);
  Vector2d lo = big, hi = -big;
  for (int i = 0; i <= n; ++i) bounds(i, lo, hi);
  hits_.clear();
  world_->query(lo - grow, hi + grow, hits_);
  ++queries_;
  if (!hits_.empty()) {
    for (int s = 0; s < n; ++s) {
      lo = big;
      hi = -big;
      bounds(s, lo, hi);
      bounds(s + 1, lo, hi);
      hits_.clear();
      world_->query(lo - grow, hi + grow, hits_);
      ++queries_;
      for (const int k : hits_) {
        const Obstacle& o = m_.obstacles[k];
        const Vector2d c = o.center + at[k];
        ContactPair p;
        p.obstacle = k;
        p.friction = o.friction;
        if (o.kind == Obstacle::Kind::Pin) {
          p.kind = ContactPair::Kind::PointSegment;
          p.wire = s;
          p.a = c;
          p.rho = o.radius + r;
          pairs_.push_back(p);
          continue;
        }
        p.rho = r;
        p.kind = ContactPair::Kind::PointSegment;
        p.wire = s;
        for (const Vector2d& q : o.corners) {
          p.a = c + q;
          pairs_.push_back(p);
        }
        // a node near an edge lies in the box of the segment it starts (the last node: the last segment)
        p.kind = ContactPair::Kind::NodeEdge;
        for (int i = s; i <= (s == n - 1 ? n : s); ++i)
          for (const auto& [ea, eb] : o.edges) {
            p.wire = i;
            p.a = c + o.corners[ea];
            p.b = c + o.corners[eb];
            pairs_.push_back(p);
          }
      }
    }
  }
  if (profile_) query_seconds_ += std::chrono::duration<double>(clock::now() - t0).count();
}

// [SECTION] self-contact

// Broad phase: sweep and prune over the segments' boxes (over x and, with dx, x + dx), along
// the axis on which the wire spreads more. The order is kept from call to call and sorted by
// insertion, so a wire that moves a little costs O(n). A node is tested from the segment it
// starts (the last node from the last segment), so each node-segment pair comes up once.
template <class F>
void WireSolver::sweep_segments(const Eigen::VectorXd& x, const Eigen::VectorXd* dx, double reach, F&& f) const {
  const int n = m_.n;
  box_lo_.resize(n + 1);
  box_hi_.resize(n + 1);
  Vector2d lo_all(1e300, 1e300), hi_all(-1e300, -1e300);
  for (int i = 0; i <= n; ++i) {
    const Vector2d p = node(x, i);
    box_lo_[i] = box_hi_[i] = p;
    if (dx) {
      const Vector2d q = p + node(*dx, i);
      box_lo_[i] = box_lo_[i].cwiseMin(q);
      box_hi_[i] = box_hi_[i].cwiseMax(q);
    }
    lo_all = lo_all.cwiseMin(box_lo_[i]);
    hi_all = hi_all.cwiseMax(box_hi_[i]);
  }
  const int axis = hi_all.x() - lo_all.x() >= hi_all.y() - lo_all.y() ? 0 : 1;
  seg_lo_.resize(n);
  seg_hi_.resize(n);
  for (int sg = 0; sg < n; ++sg) {
    seg_lo_[sg] = box_lo_[sg].cwiseMin(box_lo_[sg + 1]);
    seg_hi_[sg] = box_hi_[sg].cwiseMax(box_hi_[sg + 1]);
  }
  if (static_cast<int>(sweep_.size()) != n) {
    sweep_.resize(n);
    for (int sg = 0; sg < n; ++sg) sweep_[sg] = sg;
  }
  auto key = [&](int sg) { return seg_lo_[sg][axis]; };
  for (int a = 1; a < n; ++a)  // insertion sort: nearly sorted from the last call
    for (int b = a; b > 0 && key(sweep_[b - 1]) > key(sweep_[b]); --b) std::swap(sweep_[b - 1], sweep_[b]);
  const int other = 1 - axis, skip = m_.self_skip;
  for (int a = 0; a < n; ++a) {
    const int sa = sweep_[a];
    const double end = seg_hi_[sa][axis] + reach;
    for (int b = a + 1; b < n && key(sweep_[b]) <= end; ++b) {
      const int sb = sweep_[b];
      if (std::abs(sa - sb) < skip) continue;  // their nodes and segments are all nearer than self_skip
      if (seg_lo_[sa][other] > seg_hi_[sb][other] + reach || seg_lo_[sb][other] > seg_hi_[sa][other] + reach) continue;
      f(sa, sb);
      f(sb, sa);
    }
  }
}

// for segments s and t whose boxes are within reach: the nodes s starts (s's first node, and
// the last node for the last segment) against segment t, at least self_skip nodes apart
template <class F>
void WireSolver::node_segment_pairs(int s, int t, double reach, F&& f) const {
  const int n = m_.n;
  for (int i = s; i <= (s == n - 1 ? n : s); ++i) {
    if (std::min(std::abs(i - t), std::abs(i - t - 1)) < m_.self_skip) continue;
    const Vector2d &lo = box_lo_[i], &hi = box_hi_[i];
    if (lo.x() > seg_hi_[t].x() + reach || seg_lo_[t].x() > hi.x() + reach || lo.y() > seg_hi_[t].y() + reach ||
        seg_lo_[t].y() > hi.y() + reach)
      continue;
    f(i, t);
  }
}

// the node-segment pairs within the reach 2 r + dhat of each other, over x or the step x + dx
void WireSolver::gather_self_pairs(const Eigen::VectorXd& x, const Eigen::VectorXd* dx) {
  const double reach = 2 * m_.cfg.wire.radius + m_.barrier.dhat;
  // a quick exit for a wire far from touching itself: if every segment's direction is within an
  // angle beta of the chord's, two points of the wire at arc distance s are at least s cos(beta)
  // apart, so a node and a segment self_skip nodes apart are at least self_skip l cos(beta) apart;
  // along a step they approach by at most twice the largest move of a node
  {
    const int n = m_.n;
    const Vector2d chord = node(x, n) - node(x, 0);
    const double cl = chord.norm();
    if (cl > 0) {
      const Vector2d u = chord / cl;
      double cos_beta = 1.0;
      for (int sg = 0; sg < n && cos_beta > 0; ++sg) {
        const Vector2d e = node(x, sg + 1) - node(x, sg);
        cos_beta = std::min(cos_beta, e.dot(u) / e.norm());
      }
      double move = 0;
      if (dx)
        for (int i = 0; i <= n; ++i) move = std::max(move, node(*dx, i).norm());
      if (cos_beta > 0 && m_.self_skip * m_.l * cos_beta - 2 * move > reach) return;
    }
  }
  ContactPair p;
  p.kind = ContactPair::Kind::NodeSegment;
  p.obstacle = -1;
  p.rho = 2 * m_.cfg.wire.radius;
  p.friction = m_.self_friction;
  sweep_segments(x, dx, reach, [&](int s, int t) {
    node_segment_pairs(s, t, reach, [&](int i, int sg) {
      // the boxes' candidates by their distance: along a step it falls by at most the node's
      // move relative to the segment's ends (see step_bound)
      double d = point_segment_distance(node(x, i), node(x, sg), node(x, sg + 1));
      if (dx)
        d -= std::max((node(*dx, i) - node(*dx, sg)).norm(), (node(*dx, i) - node(*dx, sg + 1)).norm());
      if (d > reach) return;
      p.wire = i;
      p.segment = sg;
      pairs_.push_back(p);
    });
  });
}

double WireSolver::self_gap(const Eigen::VectorXd& x) const {
  const int n = m_.n, k = m_.self_skip;
  // a first bound from the nearest pairs along the wire, then every pair of boxes within it
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= n; ++i)
    for (const int sg : {i + k, i - k - 1})
      if (sg >= 0 && sg < n) best = std::min(best, point_segment_distance(node(x, i), node(x, sg), node(x, sg + 1)));
  if (std::isinf(best)) return best;  // too short a wire to have such a pair
  const double reach = best;
  sweep_segments(x, nullptr, reach, [&](int s, int t) {
    node_segment_pairs(s, t, reach, [&](int i, int sg) {
      best = std::min(best, point_segment_distance(node(x, i), node(x, sg), node(x, sg + 1)));
    });
  });
  return best - 2 * m_.cfg.wire.radius;
}

// the largest fraction of the step dx from x (at most 1) along which no gap falls below a tenth
// of what it is at x, by additive continuous collision detection (Li et al. 2021): a point-segment
// distance changes by at most the largest displacement of the points that define it, so from a
// point of the path with gap d the path may go on by (d - d_min) / move. A step that slides along
// an obstacle advances in many such pieces, each checked; one that approaches stops short of it.
// Gathers the pairs of the whole step.
double WireSolver::step_bound(const Eigen::VectorXd& x, const Eigen::VectorXd& dx) {
  gather_pairs(x, &dx);
  double alpha = 1.0;
  ccd_ = x;  // a pair's gap reads only its own dofs, which are set before each read
  for (const ContactPair& p : pairs_) {
    const double d0 = pair_gap(p, x);
    if (!(d0 > 0)) return 0.0;
    // the pair's distance changes by at most the largest move of its points relative to each
    // other (for self-contact, of the node relative to either end of the segment: parts of the
    // wire that move together do not approach)
    int nodes[3];
    const int m = p.nodes(nodes);
    double move = node(dx, nodes[0]).norm();
    if (m == 2) move = std::max(move, node(dx, nodes[1]).norm());
    if (m == 3)
      move = std::max((node(dx, nodes[0]) - node(dx, nodes[1])).norm(), (node(dx, nodes[0]) - node(dx, nodes[2])).norm());
    const double d_min = 0.1 * d0;
    if (move * alpha <= d0 - d_min) continue;  // cannot come that close within the step
    double t = 0, d = d0;
    for (int it = 0; it < 64 && t < alpha; ++it) {
      t += (d - d_min) / move;
      if (t >= alpha) break;
      for (int k = 0; k < m; ++k) ccd_.segment<2>(2 * nodes[k]) = node(x, nodes[k]) + t * node(dx, nodes[k]);
      d = pair_gap(p, ccd_);
      if (!(d > d_min)) {  // rounding: stop at the last safe point
        t -= 0.5 * (d0 - d_min) / move;
        break;
      }
      if (d - d_min < 1e-3 * (d0 - d_min)) break;  // it approaches: this is as far as it goes
    }
    alpha = std::clamp(t, 0.0, alpha);
  }
  return alpha;
}

// friction of every pair inside dhat at the start of the substep: its normal force, tangent and
// contact point, and how far its obstacle has been moved since the last substep
void WireSolver::lag_friction(const WireState& s) {
  lag_.clear();
  bool any = m_.self_contact && m_.self_friction > 0;
  for (const Obstacle& o : m_.obstacles) any = any || o.friction > 0;
  if (!any) return;
  // where the obstacles were at the start (a moved one is less than half its gap away: the
  // broad phase, which sees it moved, still finds the pairs)
  gather_pairs(s.x, nullptr, &offsets_committed_);
  for (const ContactPair& p : pairs_) {
    if (!(p.friction > 0)) continue;
    const double d = pair_gap(p, s.x);
    if (!(d > 0 && d < m_.barrier.dhat)) continue;
    FrictionLag f;
    f.pair = p;
    f.force = p.friction * -m_.barrier.d1(d);
    Vector2d normal;
    contact_frame(p, s.x, f.w, normal);
    f.tangent = Vector2d(-normal.y(), normal.x());
    f.shift = p.obstacle >= 0 ? Vector2d(offsets_[p.obstacle] - offsets_committed_[p.obstacle]) : Vector2d::Zero();
    lag_.push_back(f);
  }
}

double WireSolver::contact_energy(const Eigen::VectorXd& x, bool hessian) {
  const Barrier& B = m_.barrier;
  double E = 0;
  Vector6d g;
  Matrix6d H;
  for (const ContactPair& p : pairs_) {
    const double d = pair_gap(p, x);  // the derivatives only for a pair inside the barrier's reach
    if (!(d > 0)) return std::numeric_limits<double>::infinity();
    if (d >= B.dhat) continue;
    E += B.value(d);
    if (!hessian) continue;
    pair_gap(p, x, &g, &H);
    const double b1 = B.d1(d), b2 = B.d2(d);
    H = b2 * g * g.transpose() + b1 * H;
    g *= b1;
    add_pair_terms(p, g, H, g_, H_);
  }
  const FrictionSmoothing f0{m_.cfg.scene.friction_speed * h_};
  for (const FrictionLag& f : lag_) {
    const double u = slip(f, x, s0_->x);
    E += f.force * f0.value(u);
    if (!hessian) continue;
    int nodes[3];
    const int m = f.pair.nodes(nodes);
    Vector6d w = Vector6d::Zero();  // d u / d x over the pair's dofs
    for (int k = 0; k < m; ++k) w.segment<2>(2 * k) = f.w[k] * f.tangent;
    g = f.force * f0.d1(u) * w;
    H = f.force * f0.d2(u) * w * w.transpose();
    add_pair_terms(f.pair, g, H, g_, H_);
  }
  return E;
}

// per obstacle: the barrier's and friction's forces of the wire on it at the accepted positions
// x_new (s still holds the substep's start), and the smallest gap; for the wire on itself, the
// normal forces of its pairs (its smallest gap, an exhaustive search, is left to whoever reports
// it: self_gap(), once a control step in WireEnv)
void WireSolver::contact_report(const Eigen::VectorXd& x_new, WireState& s) {
  s.contacts.assign(m_.obstacles.size(), ContactForce{});
  s.self_contact = SelfContact{};
  gather_pairs(x_new, nullptr);
  Vector6d g;
  for (const ContactPair& p : pairs_) {
    const double d = pair_gap(p, x_new, &g);
    if (!(d > 0 && d < m_.barrier.dhat)) continue;
    const double b1 = m_.barrier.d1(d);  // the wire is pushed along +grad d by -b1 grad d
    if (p.obstacle < 0) {
      s.self_contact.force += -b1;
      ++s.self_contact.pairs;
      continue;
    }
    ContactForce& c = s.contacts[p.obstacle];
    int nodes[3];
    const int m = p.nodes(nodes);
    Vector2d sum = Vector2d::Zero();
    for (int k = 0; k < m; ++k) sum += g.segment<2>(2 * k);
    c.normal += b1 * sum;
    ++c.pairs;
  }
  const FrictionSmoothing f0{m_.cfg.scene.friction_speed * h_};
  for (const FrictionLag& f : lag_)
    if (f.pair.obstacle >= 0)
      s.contacts[f.pair.obstacle].friction += f.force * f0.d1(slip(f, x_new, s.x)) * f.tangent;
  for (size_t k = 0; k < m_.obstacles.size(); ++k)
    s.contacts[k].gap = wire_gap(m_.obstacles[k], offsets_[k], x_new, m_.cfg.wire.radius);
  offsets_committed_ = offsets_;
}

}  // namespace ductile
