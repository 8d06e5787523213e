#include "core/model/box2d_chain.hpp"

#include <box2d/box2d.h>
#include <cmath>

namespace ductile {

Box2DChain::Box2DChain(const WireModel& m) : length_(m.cfg.wire.length) {
  const float Ls = static_cast<float>(Box2DScale::length);
  world_ = std::make_unique<b2World>(b2Vec2(0.0f, static_cast<float>(-m.cfg.sim.gravity * Ls)));
  b2BodyDef gd;
  gd.type = b2_staticBody;
  gd.position.Set(0, 0);
  grip_a_ = world_->CreateBody(&gd);
  b2BodyDef bd;
  bd.type = b2_dynamicBody;
  bd.position.Set(static_cast<float>(m.cfg.wire.length * Ls), 0);
  grip_b_ = world_->CreateBody(&bd);
  b2MassData md;
  md.mass = static_cast<float>(m.cfg.gripper.mass * Box2DScale::mass);
  md.center.SetZero();
  md.I = md.mass;  // a nominal 1 cm radius of gyration; the grip does not rotate
  grip_b_->SetMassData(&md);
  grip_b_->SetFixedRotation(true);

  const double seg_mass = m.mass[1] > 0 ? m.mass[1] : 2 * m.mass[0];
  for (int i = 0; i < m.n; ++i) {
    b2BodyDef sd;
    sd.type = b2_dynamicBody;
    sd.position.Set(static_cast<float>((i + 0.5) * m.l * Ls), 0);
    b2Body* b = world_->CreateBody(&sd);
    b2MassData smd;
    smd.mass = static_cast<float>(seg_mass * Box2DScale::mass);
    smd.center.SetZero();
    const float len = static_cast<float>(m.l * Ls);
    smd.I = smd.mass * len * len / 12.0f;
    b->SetMassData(&smd);
    segments_.push_back(b);
  }
  auto revolute = [&](b2Body* a, b2Body* b, double x) {
    b2RevoluteJointDef jd;
    jd.Initialize(a, b, b2Vec2(static_cast<float>(x * Ls), 0));
    jd.collideConnected = false;
    return static_cast<b2RevoluteJoint*>(world_->CreateJoint(&jd));
  };
  joints_.push_back(revolute(grip_a_, segments_.front(), 0.0));
  for (int j = 1; j < m.n; ++j) joints_.push_back(revolute(segments_[j - 1], segments_[j], j * m.l));
  joints_.push_back(revolute(segments_.back(), grip_b_, m.cfg.wire.length));

  b2PrismaticJointDef pd;
  pd.Initialize(grip_a_, grip_b_, grip_b_->GetPosition(), b2Vec2(1, 0));
  pd.enableLimit = true;
  pd.lowerTranslation = static_cast<float>((m.cfg.gripper.travel_min - 1.0) * m.cfg.wire.length * Ls);
  pd.upperTranslation = static_cast<float>((m.cfg.gripper.travel_max - 1.0) * m.cfg.wire.length * Ls);
  pd.enableMotor = true;
  pd.maxMotorForce = static_cast<float>(m.cfg.gripper.max_force * Box2DScale::force);
  pd.motorSpeed = 0;
  axis_ = static_cast<b2PrismaticJoint*>(world_->CreateJoint(&pd));
}

Box2DChain::~Box2DChain() = default;

void Box2DChain::sync(const WireState& s, double motor_speed) {
  const double Ls = Box2DScale::length;
  const int n = num_segments();
  for (int i = 0; i < n; ++i) {
    const double ex = s.x[2 * i + 2] - s.x[2 * i], ey = s.x[2 * i + 3] - s.x[2 * i + 1];
    const double cx = 0.5 * (s.x[2 * i + 2] + s.x[2 * i]), cy = 0.5 * (s.x[2 * i + 3] + s.x[2 * i + 1]);
    segments_[i]->SetTransform(b2Vec2(static_cast<float>(cx * Ls), static_cast<float>(cy * Ls)),
                               static_cast<float>(std::atan2(ey, ex)));
    const double vx = 0.5 * (s.v[2 * i + 2] + s.v[2 * i]), vy = 0.5 * (s.v[2 * i + 3] + s.v[2 * i + 1]);
    const double dvx = s.v[2 * i + 2] - s.v[2 * i], dvy = s.v[2 * i + 3] - s.v[2 * i + 1];
    segments_[i]->SetLinearVelocity(b2Vec2(static_cast<float>(vx * Ls), static_cast<float>(vy * Ls)));
    segments_[i]->SetAngularVelocity(static_cast<float>((ex * dvy - ey * dvx) / (ex * ex + ey * ey)));
  }
  grip_b_->SetTransform(b2Vec2(static_cast<float>(s.x[2 * n] * Ls), static_cast<float>(s.x[2 * n + 1] * Ls)), 0);
  grip_b_->SetLinearVelocity(b2Vec2(static_cast<float>(s.v[2 * n] * Ls), 0));
  axis_->SetMotorSpeed(static_cast<float>(motor_speed * Ls));
}

}  // namespace ductile
