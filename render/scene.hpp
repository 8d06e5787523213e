// ductile — what a frame shows, built into a DrawList from the simulation state (GPU-free).
//
// The scene (wire coloured by permanent bend, curvature or peak fibre strain, grips, prismatic axis with its
// travel limits, goal ghost, scale bar), the curvature panel (current vs goal per tracked point),
// the distance L over time with the threshold, and a heads-up line.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/task/env.hpp"
#include "core/model/wire.hpp"
#include "render/draw_list.hpp"
#include "render/plot.hpp"

namespace ductile {

/// Colours of the scene.
struct Theme {
  Color background{250, 250, 248, 255};
  Color wire{40, 70, 160, 255};      ///< elastic wire
  Color plastic{220, 50, 30, 255};   ///< the colour of a full scale (below)
  Color goal{120, 200, 120, 255};    ///< goal ghost
  Color preview{230, 170, 60, 255};  ///< a second ghost (goal designer preview)
  Color gripper{90, 90, 90, 255};
  Color axis{150, 150, 150, 255};
  Color limit{200, 80, 80, 255};
  Color text{25, 25, 25, 255};
  Color obstacle{150, 130, 110, 255};      ///< pins, boxes, the table
  Color contact{200, 40, 160, 255};        ///< contact points and the forces on the obstacles
  float force_pixels_per_newton = 150.0f;  ///< length of a contact force arrow (capped at 90 px)
  float rest_curvature_full = 50.0f;       ///< 1/m of permanent bend (rest curvature) shown as fully `plastic`
  float curvature_full = 100.0f;           ///< 1/m shown as fully `plastic` when colouring by curvature
  float strain_full = 0.05f;               ///< peak outer-fibre strain shown as fully `plastic`
};

/// What the wire's colour shows.
enum class ColorBy {
  Plastic,    ///< the permanent bend: the curvature left on elastic unloading
  Curvature,  ///< the current curvature
  Strain,     ///< the peak outer-fibre strain reached so far
};

/// Everything a frame shows.
struct FrameContent {
  const WireModel* model = nullptr;
  const WireState* state = nullptr;
  Eigen::MatrixXd goal_wire;              ///< m, goal node positions ((n+1) x 2), empty: none
  Eigen::MatrixXd preview_wire;           ///< m, optional second ghost
  std::vector<double> kappa, goal_kappa;  ///< observed curvature, current and goal
  std::vector<double> distance_history;   ///< L per control step so far
  double control_dt = 0.04;               ///< s per control step (x axis of the L plot)
  double threshold = 0.06;
  ColorBy color_by = ColorBy::Plastic;
  std::vector<Eigen::Vector2d> obstacle_offsets;  ///< m, per obstacle: moved from where the scene puts it
  // heads-up line
  double time = 0, action = 0, force = 0, distance = 0, reward = 0, episode_return = 0;
  long step = 0;
};

/// Maps world metres to pixels in a rectangle: fits the scene's extent, then zoom and pan.
struct SceneView {
  Eigen::Vector2f min{0, 0}, max{0, 0};  ///< px, the viewport
  float zoom = 1.0f;                     ///< 1 fits the wire's working area
  Eigen::Vector2f pan{0, 0};             ///< px
  float pixels_per_metre = 0;            ///< set by fit()
  Eigen::Vector2f origin{0, 0};          ///< px position of the world origin (the fixed grip)
  void fit(const WireModel& m);
  Eigen::Vector2f to_px(double x, double y) const {
    return {origin.x() + static_cast<float>(x) * pixels_per_metre,
            origin.y() - static_cast<float>(y) * pixels_per_metre};
  }
  /// World metres of a pixel position.
  Eigen::Vector2d to_world(Eigen::Vector2f p) const {
    return {(p.x() - origin.x()) / pixels_per_metre, (origin.y() - p.y()) / pixels_per_metre};
  }
};

/// The wire scene in the view's rectangle.
void draw_scene(DrawList& dl, const FrameContent& f, const SceneView& view, const Theme& theme = {});
/// Current vs goal curvature per tracked point.
PlotArea draw_curvature_panel(DrawList& dl, const FrameContent& f, Eigen::Vector2f min, Eigen::Vector2f max);
/// L over time with the threshold line.
PlotArea draw_distance_panel(DrawList& dl, const FrameContent& f, Eigen::Vector2f min, Eigen::Vector2f max);
/// The heads-up text line.
std::string hud_text(const FrameContent& f);

/// Frame content of an environment's current state; `goal_wire` may be empty, `last` is the
/// result of the last step (null before the first).
FrameContent frame_from_env(const WireEnv& env, const Eigen::MatrixXd& goal_wire,
                            const std::vector<double>& distance_history, const StepResult* last, double action);

/// The full frame used by `ductile render`: HUD, scene above, the two panels below.
/// Returns the scene view it used.
SceneView build_frame(DrawList& dl, const FrameContent& f, const Theme& theme = {});

}  // namespace ductile
