// ductile — the wire as a Box2D revolute-joint chain.
//
// Box2D holds the rigid-body picture of the scene: one body per segment joined by revolute
// joints, the two grips (the moving one on a prismatic joint with its velocity motor, force limit
// and travel limits). Box2D's iterative solver cannot integrate the stiff chain (docs/physics.md
// measures it), so the wire solver computes the motion and sync() writes it into the bodies; joint
// angles, body poses and velocities can then be read through Box2D's API.
//
// Box2D is tuned for bodies of 0.1 to 10 units, so the chain is built in internal units:
// 1 length unit = 1 cm, 1 mass unit = 1 g, 1 time unit = 1 s (force unit = 1e-5 N).
#pragma once

#include <memory>
#include <vector>

#include "core/model/wire.hpp"

class b2World;
class b2Body;
class b2RevoluteJoint;
class b2PrismaticJoint;

namespace ductile {

/// Internal Box2D scales (SI value times scale = Box2D value).
struct Box2DScale {
  static constexpr double length = 100.0;  ///< units per m
  static constexpr double mass = 1000.0;   ///< units per kg
  static constexpr double force = 1e5;     ///< units per N (mass * length / time^2)
  static constexpr double torque = 1e7;    ///< units per N m
};

class Box2DChain {
public:
  explicit Box2DChain(const WireModel& m);
  ~Box2DChain();
  Box2DChain(const Box2DChain&) = delete;
  Box2DChain& operator=(const Box2DChain&) = delete;

  /// Writes poses and velocities of the wire state into the bodies; sets the motor speed.
  void sync(const WireState& s, double motor_speed);

  b2World& world() { return *world_; }
  int num_segments() const { return static_cast<int>(segments_.size()); }
  b2Body* segment(int i) const { return segments_[i]; }
  /// Joint j = 0 .. n; 0 and n join the grips to the end segments.
  b2RevoluteJoint* joint(int j) const { return joints_[j]; }
  b2PrismaticJoint* axis() const { return axis_; }
  b2Body* moving_grip() const { return grip_b_; }

private:
  std::unique_ptr<b2World> world_;
  std::vector<b2Body*> segments_;
  std::vector<b2RevoluteJoint*> joints_;
  b2Body* grip_a_ = nullptr;
  b2Body* grip_b_ = nullptr;
  b2PrismaticJoint* axis_ = nullptr;
  double length_ = 0;
};

}  // namespace ductile
