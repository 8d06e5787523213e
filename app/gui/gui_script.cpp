#include "app/gui/gui_script.hpp"

#include <GLFW/glfw3.h>  // the key codes only

#include <algorithm>
#include <charconv>
#include <cmath>
#include <functional>
#include <sstream>

#include "core/task/goal.hpp"
#include "core/util/io.hpp"

namespace ductile {

namespace {
int key_code(const std::string& name) {
  if (name == "space") return GLFW_KEY_SPACE;
  if (name == "left") return GLFW_KEY_LEFT;
  if (name == "right") return GLFW_KEY_RIGHT;
  if (name == "up") return GLFW_KEY_UP;
  if (name == "down") return GLFW_KEY_DOWN;
  if (name == "r") return GLFW_KEY_R;
  if (name == "s") return GLFW_KEY_S;
  if (name == "f1") return GLFW_KEY_F1;
  if (name == "?") return GLFW_KEY_SLASH;
  return -1;
}
}  // namespace

std::vector<std::pair<int, GuiEvent>> parse_gui_script(const std::string& path) {
  return parse_gui_script_text(read_text_file(path), printable(path, 200));
}

namespace {
std::vector<std::string> words(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream ls(line);
  for (std::string w; ls >> w;) out.push_back(w);
  return out;
}
// a whole token as a number in [lo, hi], else InputError(what)
double script_number(const std::string& t, double lo, double hi, const std::function<InputError(std::string)>& bad,
                     const std::string& what) {
  double v = 0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  if (r.ec != std::errc() || r.ptr != t.data() + t.size() || !(v >= lo && v <= hi))
    throw bad(what + ": '" + printable(t, 40) + "' is not a number in [" + num(lo) + ", " + num(hi) + "]");
  return v;
}
}  // namespace

std::vector<std::pair<int, GuiEvent>> parse_gui_script_text(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::vector<std::pair<int, GuiEvent>> out;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    auto bad = [&](const std::string& why) { return InputError(name + ":" + std::to_string(lineno) + ": " + why); };
    if (const auto h = line.find('#'); h != std::string::npos) line.resize(h);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::vector<std::string> w = words(line);
    if (w.empty()) continue;
    if (w.size() < 2) throw bad("expected 'FRAME EVENT ...'");
    if (w[0].find_first_not_of("0123456789") != std::string::npos)
      throw bad("frame '" + printable(w[0], 40) + "' is not a whole number");
    const int frame = static_cast<int>(script_number(w[0], 0, kMaxScriptFrame, bad, "frame"));
    const std::string& what = w[1];
    auto arity = [&](size_t n, const char* usage) {
      if (w.size() != n + 2) throw bad(what + " takes " + usage);
    };
    GuiEvent e;
    if (what == "mouse") {
      e.kind = GuiEvent::MouseMove;
      arity(2, "X Y (pixels)");
      e.x = static_cast<float>(script_number(w[2], -1e5, 1e5, bad, "mouse X"));
      e.y = static_cast<float>(script_number(w[3], -1e5, 1e5, bad, "mouse Y"));
    } else if (what == "button_down" || what == "button_up") {
      e.kind = what == "button_down" ? GuiEvent::MouseDown : GuiEvent::MouseUp;
      arity(0, "no argument");
    } else if (what == "wheel") {
      e.kind = GuiEvent::Wheel;
      arity(1, "a number of notches");
      e.y = static_cast<float>(script_number(w[2], -100, 100, bad, "wheel"));
    } else if (what == "key_down" || what == "key_up") {
      e.kind = what == "key_down" ? GuiEvent::KeyDown : GuiEvent::KeyUp;
      arity(1, "a key (space, left, right, up, down, r, s, f1, ?)");
      e.key = key_code(w[2]);
      if (e.key < 0) throw bad("unknown key '" + printable(w[2], 40) + "' (space, left, right, up, down, r, s, f1, ?)");
    } else if (what == "set_goal" || what == "run_policy" || what == "screenshot" || what == "reset") {
      e.kind = GuiEvent::Command;
      e.command = what;
      arity(0, "no argument");
    } else if (what == "preview" || what == "random" || what == "jog_speed") {
      e.kind = GuiEvent::Command;
      e.command = what;
      arity(1, what == "preview" ? "A,P,D" : what == "random" ? "a number of frames" : "a fraction in [0, 1]");
      e.argument = w[2];
      try {
        if (what == "preview") parse_sine(e.argument);
      } catch (const InputError& ex) {
        throw bad(ex.what());
      }
      if (what == "random") {
        if (e.argument.find_first_not_of("0123456789") != std::string::npos)
          throw bad("random: '" + printable(e.argument, 40) + "' is not a whole number of frames");
        script_number(e.argument, 1, kMaxScriptFrame, bad, "random");
      }
      if (what == "jog_speed") script_number(e.argument, 0, 1, bad, "jog_speed");
    } else if (what == "add_pin") {
      e.kind = GuiEvent::Command;
      e.command = what;
      arity(1, "X,Y,R,MU (m, m, m, -)");
      e.argument = w[2];
      try {
        parse_pin_spec(e.argument);
      } catch (const InputError& ex) {
        throw bad(ex.what());
      }
    } else if (what == "load_goal" || what == "save_goal" || what == "load_policy" || what == "save_scene" ||
               what == "load_scene") {
      e.kind = GuiEvent::Command;
      e.command = what;
      const size_t at = line.find(what) + what.size();
      e.argument = line.substr(
          line.find_first_not_of(" \t", at) == std::string::npos ? line.size() : line.find_first_not_of(" \t", at));
      while (!e.argument.empty() && (e.argument.back() == ' ' || e.argument.back() == '\t')) e.argument.pop_back();
      if (e.argument.empty()) throw bad(what + " takes a file path");
      if (e.argument.size() > kMaxScriptPath)
        throw bad(what + ": a path of " + std::to_string(e.argument.size()) + " characters, at most " +
                  std::to_string(kMaxScriptPath));
    } else if (what == "run_baseline") {
      if (w.size() != 3 || (w[2] != "open_loop" && w[2] != "oracle" && w[2] != "nearest_neighbour" && w[2] != "mpc"))
        throw bad("run_baseline takes one of open_loop, oracle, nearest_neighbour, mpc");
      e.kind = GuiEvent::Command;
      e.command = what;
      e.argument = w[2];
    } else {
      throw bad("unknown event '" + printable(what, 40) + "'");
    }
    out.emplace_back(frame, e);
  }
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return out;
}

std::array<double, 4> parse_pin_spec(const std::string& text) {
  std::array<double, 4> v{};
  size_t at = 0;
  for (int k = 0; k < 4; ++k) {
    const size_t end = k < 3 ? text.find(',', at) : text.size();
    const std::string cell = end == std::string::npos ? std::string() : text.substr(at, end - at);
    double x = 0;
    const auto r = std::from_chars(cell.data(), cell.data() + cell.size(), x);
    if (cell.empty() || r.ec != std::errc() || r.ptr != cell.data() + cell.size() || !std::isfinite(x))
      throw InputError("add_pin: '" + printable(text, 80) + "' is not X,Y,R,MU (four numbers)");
    v[k] = x;
    if (end == std::string::npos) break;
    at = end + 1;
  }
  if (std::abs(v[0]) > 100 || std::abs(v[1]) > 100) throw InputError("add_pin: the position is beyond 100 m");
  if (!(v[2] >= 1e-5 && v[2] <= 1)) throw InputError("add_pin: radius " + num(v[2]) + " m is out of range [1e-05, 1]");
  if (!(v[3] >= 0 && v[3] <= 10)) throw InputError("add_pin: friction " + num(v[3]) + " is out of range [0, 10]");
  return v;
}

}  // namespace ductile
