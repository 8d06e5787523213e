// ductile — the desktop GUI: explore goal shapes, jog the gripper, watch policies, see the plastic
// state. The same UI loop runs in a GLFW window or headless on OSMesa with scripted input; both
// draw through render/'s GL backend (Dear ImGui's output is converted into the draw list).
#pragma once

#include <future>
#include <memory>
#include <string>
#include <vector>

#include "agents/agent.hpp"
#include "core/task/env.hpp"
#include "core/task/goal.hpp"
#include "core/util/io.hpp"
#include "render/draw_list.hpp"
#include "render/gl_backend.hpp"
#include "render/scene.hpp"
#include "app/gui/gui_script.hpp"

struct ImGuiContext;

namespace ductile {

/// The application: state in plain fields, one frame() per displayed frame.
class GuiApp {
public:
  /// `goal_file` and `policy_file` may be empty; errors in them are shown in the window.
  GuiApp(const Config& cfg, const std::string& goal_file, const std::string& policy_file, const Font& font);
  ~GuiApp();

  /// Uploads the UI font atlas to the backend (once, with the context current).
  void attach(GlBackend& backend);
  /// Applies events, advances the simulation by dt * speed (real time), builds the UI and the
  /// draw list for a width x height framebuffer.
  const DrawList& frame(double dt, int width, int height, const std::vector<GuiEvent>& events);
  /// Whether a screenshot was asked for (S key or button) since the last call.
  bool take_screenshot_request();

  // [SECTION] state (plain fields the widgets edit)
  Config cfg;   ///< the configuration of the live wire
  Config edit;  ///< the material panel's pending edit
  std::unique_ptr<WireEnv> env;
  Goal goal;     ///< the current goal (curvature and wire for the ghost)
  /// the goal is an episode instance (a goal file of version 3): every reset replays its model,
  /// start and noise
  bool has_instance = false;
  Goal preview;  ///< the goal designer's preview
  bool has_goal = false, has_preview = false;
  bool preview_pending() const { return preview_job_.valid(); }
  /// Shown in the window: printable and short enough for ImGui's 16-bit vertex indices.
  void set_error(const std::string& what) { error = printable(what, 600); }
  /// Headless runs: a frame waits for work started on a worker, so that its pixels are the same
  /// from run to run (a window never waits).
  bool wait_for_work = false;
  SineSpec designer{0.02, 8.0, 3.0};
  char goal_path[512] = "assets/goals/my_goal.json";
  char policy_path[512] = "";
  std::shared_ptr<Agent> policy;
  bool policy_running = false;
  /// a scripted baseline (open_loop, oracle, nearest_neighbour, mpc) playing its commands from a
  /// reset; they are computed on a worker (baseline_pending)
  int baseline_choice = 1;
  std::vector<double> baseline_actions;
  size_t baseline_next = 0;
  bool baseline_running = false;
  std::string baseline_name;
  bool baseline_pending() const { return baseline_job_.valid(); }
  /// Computes `name`'s commands for the current goal on the current instance, then plays them.
  void start_baseline(const std::string& name);
  bool playing = true;
  float speed = 1.0f;            ///< simulation speed, x0.25 .. x8
  float jog_fraction = 0.5f;     ///< jog speed as a fraction of gripper.max_speed
  int jog_buttons = 0;           ///< -1 / +1 while a jog button is held
  int jog_keys = 0;              ///< -1 / +1 while an arrow key is held
  int turn_buttons = 0;          ///< -1 / +1 while a turn button is held (angular action modes)
  int turn_keys = 0;             ///< -1 / +1 while the down / up arrow is held
  double grip_stiffness = 0.01;  ///< N m/rad, commanded in the compliance action mode
  bool step_once = false;
  bool show_help = false;
  int color_by = 0;        ///< ColorBy: 0 permanent bend, 1 curvature, 2 peak fibre strain
  int selected_joint = 0;  ///< joint of the moment-curvature trace
  std::string error;       ///< the last error, shown in the window
  SceneView view;
  double last_action = 0;
  StepResult last;
  std::vector<double> distance_history;
  std::vector<std::pair<float, float>> trace;  ///< (curvature 1/m, moment N m) of selected_joint
  int dragged_pin = -1;                        ///< the pin the mouse is dragging (-1: none)
  Eigen::Vector2d drag_target{0, 0};           ///< m, where the mouse wants it
  char scene_path[512] = "assets/scenes/my_scene.toml";
  /// Adds a pin (x, y, radius in m, friction) to the scene and rebuilds the wire.
  void add_pin(double x, double y, double radius, double friction);
  /// Replaces the scene (scene.* of the configuration) and rebuilds the wire.
  void set_scene(const SceneDef& scene);

private:
  void apply(const GuiEvent& e);
  void advance(double dt);
  void control_step(const Eigen::VectorXd& action);
  void build_ui(int width, int height);
  void rebuild(const Config& c);
  /// The preview is simulated on a worker thread so that the frame loop never waits for it.
  void start_preview(const SineSpec& s);
  /// Takes a finished preview (or waits for it when `wait`, as a script's set_goal does).
  void collect_preview(bool wait);
  void collect_baseline(bool wait);
  std::future<std::vector<double>> baseline_job_;
  /// nearest_neighbour's library (1,000 training-family goals, made once per configuration on the
  /// worker) and the configuration it was made for
  std::shared_ptr<std::vector<Goal>> library_ = std::make_shared<std::vector<Goal>>();
  std::shared_ptr<std::string> library_config_ = std::make_shared<std::string>();

  const Font& font_;
  DrawList list_;
  ImGuiContext* imgui_ = nullptr;
  uint32_t ui_texture_ = 0;
  double accumulator_ = 0;
  std::future<Goal> preview_job_;
  bool screenshot_ = false;
  bool mouse_down_ = false, panning_ = false;
  float mouse_x_ = 0, mouse_y_ = 0, wheel_ = 0;
  float zoom_ = 1.0f;
  void move_dragged_pin();
  void drop_pin();
  void scene_panel();
  /// Runs a file action of a button; an error is shown in the window.
  template <class F>
  void attempt(F&& f) {
    try {
      f();
    } catch (const std::exception& e) {
      set_error(e.what());
    }
  }
  /// Loads a goal; a goal made with another scene brings its scene along (the wire is rebuilt).
  void load_goal_and_scene(const std::string& path);
  Eigen::Vector2f pan_{0, 0};
};

/// Runs in a GLFW window until it is closed (or after `max_frames` if > 0). Returns an exit code.
int run_gui_window(GuiApp& app, const std::vector<std::pair<int, GuiEvent>>& script, int max_frames,
                   const std::string& screenshot_path, const std::string& screenshot_dir);
/// Runs `frames` frames at 60 Hz on OSMesa with scripted input; writes DIR/gui_000000.png at each
/// screenshot event and at the last frame.
int run_gui_headless(GuiApp& app, const std::vector<std::pair<int, GuiEvent>>& script, int frames,
                     const std::string& dir, int width, int height);

}  // namespace ductile
