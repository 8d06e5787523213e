#include "core/model/box2d_chain.hpp"

#include <box2d/box2d.h>
#include <gtest/gtest.h>

using namespace ductile;

TEST(Box2DChain, BuildsOneBodyPerSegmentWithRevoluteJointsAndAMotorisedAxis) {
  const Config c;
  const WireModel m = WireModel::build(c);
  Box2DChain chain(m);
  EXPECT_EQ(chain.num_segments(), m.n);
  EXPECT_EQ(chain.world().GetJointCount(), m.n + 2);  // n + 1 revolute joints and the prismatic axis
  EXPECT_TRUE(chain.axis()->IsMotorEnabled());
  EXPECT_NEAR(chain.axis()->GetMaxMotorForce(), c.gripper.max_force * Box2DScale::force, 1e-3);
  EXPECT_TRUE(chain.axis()->IsLimitEnabled());
  EXPECT_NEAR(chain.axis()->GetLowerLimit(), (c.gripper.travel_min - 1.0) * c.wire.length * Box2DScale::length, 1e-5);
  // internal units keep segments inside Box2D's comfortable size range
  const float seg = static_cast<float>(m.l * Box2DScale::length);
  EXPECT_GE(seg, 0.05f);
}

TEST(Box2DChain, SyncWritesPosesAndVelocities) {
  const Config c;
  const WireModel m = WireModel::build(c);
  WireSolver solver(m);
  WireState s = solver.initial_state();
  for (int k = 0; k < 20; ++k) solver.step(s, -c.gripper.max_speed);
  Box2DChain chain(m);
  chain.sync(s, -c.gripper.max_speed);
  const b2Vec2 p = chain.segment(10)->GetPosition();
  EXPECT_NEAR(p.x / Box2DScale::length, 0.5 * (s.x[20] + s.x[22]), 1e-7);
  EXPECT_NEAR(p.y / Box2DScale::length, 0.5 * (s.x[21] + s.x[23]), 1e-7);
  EXPECT_NEAR(chain.moving_grip()->GetLinearVelocity().x / Box2DScale::length, s.v[2 * m.n], 1e-6);
  EXPECT_NEAR(chain.axis()->GetMotorSpeed(), -c.gripper.max_speed * Box2DScale::length, 1e-6);
}
