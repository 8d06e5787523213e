// ductile — GUI scripts: one input event per line ("FRAME EVENT ARGS"), for headless runs, tests
// and bug reports (docs/gui.md). Parsing needs no window, no GL and no ImGui.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

namespace ductile {

/// One input event for the UI (from a script, the random tester, or tests).
struct GuiEvent {
  enum Kind { MouseMove, MouseDown, MouseUp, Wheel, KeyDown, KeyUp, Char, Command } kind = MouseMove;
  float x = 0, y = 0;             ///< MouseMove: px; Wheel: y = notches
  int key = 0;                    ///< GLFW key code for KeyDown / KeyUp, code point for Char
  std::string command, argument;  ///< Command: open PANEL, preview A,P,D, set_goal, load_goal PATH, ...
};

/// Parses a script: one event per line, "FRAME EVENT ARGS", '#' comments. Throws InputError.
///   120 key_down right | 240 key_up right | 10 mouse 300 200 | 11 button_down | 12 button_up
///   13 wheel 1 | 20 preview 0.02,8,3 | 21 set_goal | 22 load_goal PATH | 23 load_policy PATH
///   24 run_policy | 25 screenshot | 26 reset | 27 random 1000 (random events for N frames)
/// Every line is checked whole: the event's arity, numbers in range, `preview` a valid sine.
std::vector<std::pair<int, GuiEvent>> parse_gui_script(const std::string& path);
/// The same on a script's text; `name` is used in the messages.
std::vector<std::pair<int, GuiEvent>> parse_gui_script_text(const std::string& text, const std::string& name);
/// "X,Y,R,MU" of a pin (m, m, m, -) as the add_pin event takes it. Throws InputError.
std::array<double, 4> parse_pin_spec(const std::string& text);
inline constexpr int kMaxScriptFrame = 10'000'000;  ///< frames a script may name (about 46 h at 60 Hz)
inline constexpr size_t kMaxScriptPath = 4096;      ///< characters of a path in a script (PATH_MAX)

}  // namespace ductile
