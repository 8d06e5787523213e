// ductile — the wire solver's contact terms (the model is in contact.hpp, the solver in wire.cpp).
#include <chrono>
#include <cmath>

#include "core/model/wire.hpp"

namespace ductile {

using Eigen::Vector2d;

namespace {

inline Vector2d node(const Eigen::VectorXd& x, int i) { return Vector2d(x[2 * i], x[2 * i + 1]); }

// the pair's wire point at parameter t (NodeEdge: the node) and the unit normal from the obstacle
// to it at positions x
void contact_frame(const ContactPair& p, const Eigen::VectorXd& x, double& t, Vector2d& normal) {
  Vector2d w, c;
  if (p.kind == ContactPair::Kind::PointSegment) {
    const Vector2d A = node(x, p.wire), B = node(x, p.wire + 1), e = B - A;
    t = std::clamp(e.squaredNorm() > 0 ? (p.a - A).dot(e) / e.squaredNorm() : 0.0, 0.0, 1.0);
    w = A + t * e;
    c = p.a;
  } else {
    const Vector2d P = node(x, p.wire), e = p.b - p.a;
    const double s = std::clamp(e.squaredNorm() > 0 ? (P - p.a).dot(e) / e.squaredNorm() : 0.0, 0.0, 1.0);
    t = 0;
    w = P;
    c = p.a + s * e;
  }
  normal = w - c;
  const double len = normal.norm();
  normal = len > 0 ? Vector2d(normal / len) : Vector2d(0, 1);
}

// the slip of a lagged pair's wire point along its tangent, relative to the obstacle
template <class Lag>
double slip(const Lag& f, const Eigen::VectorXd& x, const Eigen::VectorXd& x0) {
  const int i = f.pair.wire;
  Vector2d du = node(x, i) - node(x0, i);
  if (f.pair.kind == ContactPair::Kind::PointSegment) du = (1.0 - f.t) * du + f.t * (node(x, i + 1) - node(x0, i + 1));
  return f.tangent.dot(du - f.shift);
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
  if (!has_contact()) return;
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
    double move = node(dx, p.wire).norm();
    if (p.kind == ContactPair::Kind::PointSegment) move = std::max(move, node(dx, p.wire + 1).norm());
    const double d_min = 0.1 * d0;
    if (move * alpha <= d0 - d_min) continue;  // cannot come that close within the step
    double t = 0, d = d0;
    for (int it = 0; it < 64 && t < alpha; ++it) {
      t += (d - d_min) / move;
      if (t >= alpha) break;
      const int first = p.first_dof(), k = p.dofs();
      ccd_.segment(first, k) = x.segment(first, k) + t * dx.segment(first, k);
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
  bool any = false;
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
    contact_frame(p, s.x, f.t, normal);
    f.tangent = Vector2d(-normal.y(), normal.x());
    f.shift = offsets_[p.obstacle] - offsets_committed_[p.obstacle];
    lag_.push_back(f);
  }
}

double WireSolver::contact_energy(const Eigen::VectorXd& x, bool hessian) {
  const Barrier& B = m_.barrier;
  double E = 0;
  Eigen::Vector4d g;
  Eigen::Matrix4d H;
  Eigen::Matrix<double, 4, 4, Eigen::RowMajor> blk;
  for (const ContactPair& p : pairs_) {
    const double d = hessian ? pair_gap(p, x, &g, &H) : pair_gap(p, x);
    if (!(d > 0)) return std::numeric_limits<double>::infinity();
    if (d >= B.dhat) continue;
    E += B.value(d);
    if (!hessian) continue;
    const double b1 = B.d1(d), b2 = B.d2(d);
    const int k = p.dofs(), first = p.first_dof();
    blk = b2 * g * g.transpose() + b1 * H;
    g_.segment(first, k) += b1 * g.head(k);
    if (k == 4) {
      H_.add_block(first, 4, blk.data());
    } else {
      const double b2x2[4] = {blk(0, 0), blk(0, 1), blk(1, 0), blk(1, 1)};
      H_.add_block(first, 2, b2x2);
    }
  }
  const FrictionSmoothing f0{m_.cfg.scene.friction_speed * h_};
  for (const FrictionLag& f : lag_) {
    const double u = slip(f, x, s0_->x);
    E += f.force * f0.value(u);
    if (!hessian) continue;
    Eigen::Vector4d w = Eigen::Vector4d::Zero();  // d u / d x over the pair's dofs
    int k = 2;
    if (f.pair.kind == ContactPair::Kind::PointSegment) {
      w << (1.0 - f.t) * f.tangent, f.t * f.tangent;
      k = 4;
    } else {
      w.head<2>() = f.tangent;
    }
    const int first = f.pair.first_dof();
    g_.segment(first, k) += f.force * f0.d1(u) * w.head(k);
    blk = f.force * f0.d2(u) * w * w.transpose();
    if (k == 4) {
      H_.add_block(first, 4, blk.data());
    } else {
      const double b2x2[4] = {blk(0, 0), blk(0, 1), blk(1, 0), blk(1, 1)};
      H_.add_block(first, 2, b2x2);
    }
  }
  return E;
}

// per obstacle: the barrier's and friction's forces of the wire on it at the accepted positions
// x_new (s still holds the substep's start), and the smallest gap
void WireSolver::contact_report(const Eigen::VectorXd& x_new, WireState& s) {
  s.contacts.assign(m_.obstacles.size(), ContactForce{});
  gather_pairs(x_new, nullptr);
  Eigen::Vector4d g;
  for (const ContactPair& p : pairs_) {
    const double d = pair_gap(p, x_new, &g);
    if (!(d > 0 && d < m_.barrier.dhat)) continue;
    ContactForce& c = s.contacts[p.obstacle];
    const double b1 = m_.barrier.d1(d);  // the wire is pushed along +grad d by -b1 grad d
    Vector2d sum = g.head<2>();
    if (p.kind == ContactPair::Kind::PointSegment) sum += g.segment<2>(2);
    c.normal += b1 * sum;
    ++c.pairs;
  }
  const FrictionSmoothing f0{m_.cfg.scene.friction_speed * h_};
  for (const FrictionLag& f : lag_)
    s.contacts[f.pair.obstacle].friction += f.force * f0.d1(slip(f, x_new, s.x)) * f.tangent;
  for (size_t k = 0; k < m_.obstacles.size(); ++k)
    s.contacts[k].gap = wire_gap(m_.obstacles[k], offsets_[k], x_new, m_.cfg.wire.radius);
  offsets_committed_ = offsets_;
}

}  // namespace ductile
