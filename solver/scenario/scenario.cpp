// TOML -> Scenario, with strict validation: every table lists its keys, every value is range checked.
#include "scenario/scenario.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "util/errors.hpp"

namespace demlab::scn {

namespace {

// list += ", " + item, written out: GCC 12 reports a false -Wrestrict on the one-line form
void append_item(std::string& list, const std::string& item) {
  if (!list.empty()) list.append(", ");
  list.append(item);
}

std::string line_of(const toml::node* n) {
  if (!n) return "";
  const auto& src = n->source();
  if (src.begin.line == 0) return "";
  return ":" + std::to_string(src.begin.line);
}

// One TOML table, with its allowed keys. Reading a key marks it as known; finish() rejects the rest.
class Section {
 public:
  Section(const toml::table* t, std::string file, std::string name)
      : t_(t), file_(std::move(file)), name_(std::move(name)) {}

  bool present() const { return t_ != nullptr; }
  bool has(const std::string& key) {
    known_.insert(key);
    return t_ && t_->contains(key);
  }

  std::string where(const std::string& key) const {
    const toml::node* n = t_ ? t_->get(key) : nullptr;
    return file_ + line_of(n) + ": [" + name_ + "] " + key;
  }

  double number(const std::string& key, std::optional<double> def, const char* unit) {
    known_.insert(key);
    const toml::node* n = t_ ? t_->get(key) : nullptr;
    if (!n) {
      if (def) return *def;
      throw InputError(file_ + ": [" + name_ + "] missing required key '" + key + "' (" + unit + ")");
    }
    if (auto v = n->value_exact<double>()) return *v;
    if (auto v = n->value_exact<int64_t>()) return static_cast<double>(*v);
    throw InputError(where(key) + ": expected a number in " + unit + ", got " + type_name(n));
  }

  double positive(const std::string& key, std::optional<double> def, const char* unit) {
    const double v = number(key, def, unit);
    if (!(v > 0) || !std::isfinite(v)) throw InputError(where(key) + " = " + fmt(v) + ": must be > 0" + with_unit(unit));
    return v;
  }
  double non_negative(const std::string& key, std::optional<double> def, const char* unit) {
    const double v = number(key, def, unit);
    if (!(v >= 0) || !std::isfinite(v)) throw InputError(where(key) + " = " + fmt(v) + ": must be >= 0" + with_unit(unit));
    return v;
  }
  double in_range(const std::string& key, std::optional<double> def, double lo, double hi, bool lo_open,
                  bool hi_open, const char* unit) {
    const double v = number(key, def, unit);
    const bool ok = (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
    if (!ok)
      throw InputError(where(key) + " = " + fmt(v) + ": allowed range " + (lo_open ? "(" : "[") + fmt(lo) + ", " +
                       fmt(hi) + (hi_open ? ")" : "]") + (unit[0] ? std::string(" ") + unit : ""));
    return v;
  }

  long integer(const std::string& key, std::optional<long> def, long lo, long hi) {
    known_.insert(key);
    const toml::node* n = t_ ? t_->get(key) : nullptr;
    if (!n) {
      if (def) return *def;
      throw InputError(file_ + ": [" + name_ + "] missing required key '" + key + "'");
    }
    auto v = n->value_exact<int64_t>();
    if (!v) throw InputError(where(key) + ": expected an integer, got " + type_name(n));
    if (*v < lo || *v > hi)
      throw InputError(where(key) + " = " + std::to_string(*v) + ": allowed range [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "]");
    return static_cast<long>(*v);
  }

  bool boolean(const std::string& key, bool def) {
    known_.insert(key);
    const toml::node* n = t_ ? t_->get(key) : nullptr;
    if (!n) return def;
    auto v = n->value_exact<bool>();
    if (!v) throw InputError(where(key) + ": expected true or false, got " + type_name(n));
    return *v;
  }

  std::string string(const std::string& key, std::optional<std::string> def,
                     const std::vector<std::string>& allowed = {}) {
    known_.insert(key);
    const toml::node* n = t_ ? t_->get(key) : nullptr;
    if (!n) {
      if (def) return *def;
      throw InputError(file_ + ": [" + name_ + "] missing required key '" + key + "'");
    }
    auto v = n->value_exact<std::string>();
    if (!v) throw InputError(where(key) + ": expected a string, got " + type_name(n));
    if (!allowed.empty()) {
      bool ok = false;
      std::string list;
      for (const auto& a : allowed) {
        ok = ok || a == *v;
        std::string quoted = "\"";
        quoted.append(a).append("\"");
        append_item(list, quoted);
      }
      if (!ok) throw InputError(where(key) + " = \"" + *v + "\": allowed values " + list);
    }
    return *v;
  }

  std::vector<double> numbers(const std::string& key) {
    known_.insert(key);
    std::vector<double> out;
    const toml::node* n = t_ ? t_->get(key) : nullptr;
    if (!n) return out;
    const toml::array* a = n->as_array();
    if (!a) throw InputError(where(key) + ": expected an array of numbers");
    for (const auto& e : *a) {
      if (auto v = e.value_exact<double>()) out.push_back(*v);
      else if (auto w = e.value_exact<int64_t>()) out.push_back(static_cast<double>(*w));
      else throw InputError(where(key) + ": every element must be a number");
    }
    return out;
  }

  std::vector<std::string> strings(const std::string& key) {
    known_.insert(key);
    std::vector<std::string> out;
    const toml::node* n = t_ ? t_->get(key) : nullptr;
    if (!n) return out;
    const toml::array* a = n->as_array();
    if (!a) throw InputError(where(key) + ": expected an array of strings");
    for (const auto& e : *a) {
      auto v = e.value_exact<std::string>();
      if (!v) throw InputError(where(key) + ": every element must be a string");
      out.push_back(*v);
    }
    return out;
  }

  void finish() const {
    if (!t_) return;
    for (const auto& [k, v] : *t_) {
      const std::string key(k.str());
      if (!known_.count(key)) {
        std::string list;
        for (const auto& kk : known_) append_item(list, kk);
        throw InputError(file_ + line_of(&v) + ": [" + name_ + "] unknown key '" + key + "'; known keys: " + list);
      }
    }
  }

  static std::string with_unit(const char* unit) { return unit[0] ? std::string(" ") + unit : std::string(); }
  static std::string fmt(double v) {
    std::ostringstream os;
    os << v;
    return os.str();
  }

 private:
  static std::string type_name(const toml::node* n) {
    switch (n->type()) {
      case toml::node_type::string: return "a string";
      case toml::node_type::integer: return "an integer";
      case toml::node_type::floating_point: return "a number";
      case toml::node_type::boolean: return "a boolean";
      case toml::node_type::array: return "an array";
      case toml::node_type::table: return "a table";
      default: return "a date/time";
    }
  }
  const toml::table* t_;
  std::string file_;
  std::string name_;
  std::set<std::string> known_;
};

const toml::table* table_of(const toml::table& root, const std::string& name, const std::string& file) {
  const toml::node* n = root.get(name);
  if (!n) return nullptr;
  const toml::table* t = n->as_table();
  if (!t) throw InputError(file + line_of(n) + ": '" + name + "' must be a table ([" + name + "])");
  return t;
}

}  // namespace

Scenario parse_scenario(const std::string& text, const std::string& path) {
  Scenario sc;
  sc.path = path;
  sc.text = text;
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << path << ":" << e.source().begin.line << ": TOML syntax error: " << e.description();
    throw InputError(os.str());
  }
  static const std::set<std::string> kTop = {"run",        "material", "interaction", "contact", "box",
                                             "grains",     "time",     "neighbor",    "settle",  "foundation",
                                             "surcharge",  "loading",  "hold",        "failure",    "effects", "output"};
  for (const auto& [k, v] : root) {
    if (!kTop.count(std::string(k.str()))) {
      std::string list;
      for (const auto& t : kTop) append_item(list, t);
      throw InputError(path + line_of(&v) + ": unknown section '" + std::string(k.str()) + "'; known: " + list);
    }
  }

  {
    Section s(table_of(root, "run", path), path, "run");
    sc.name = s.string("name", std::filesystem::path(path).stem().string());
    sc.seed = static_cast<std::uint64_t>(s.integer("seed", 12345, 0, std::numeric_limits<int64_t>::max()));
    sc.threads = static_cast<int>(s.integer("threads", 0, 0, 1024));
    sc.gravity = s.non_negative("gravity", 9.81, "m/s^2");
    s.finish();
  }

  // materials: [[material]] array of tables
  if (const toml::node* n = root.get("material")) {
    const toml::array* arr = n->as_array();
    if (!arr || !arr->is_array_of_tables())
      throw InputError(path + line_of(n) + ": 'material' must be an array of tables ([[material]])");
    for (std::size_t i = 0; i < arr->size(); ++i) {
      Section s(arr->get(i)->as_table(), path, "material #" + std::to_string(i + 1));
      MaterialEntry e;
      e.name = s.string("name", std::nullopt);
      e.youngs_modulus = s.positive("youngs_modulus", std::nullopt, "Pa");
      e.poisson_ratio = s.in_range("poisson_ratio", std::nullopt, -1.0, 0.5, true, true, "");
      e.density = s.non_negative("density", std::nullopt, "kg/m^3");
      s.finish();
      for (const auto& o : sc.materials)
        if (o.name == e.name) throw InputError(s.where("name") + ": material '" + e.name + "' defined twice");
      sc.materials.push_back(e);
    }
  }
  if (sc.materials.empty()) throw InputError(path + ": no [[material]] given");
  auto check_material = [&](Section& s, const std::string& key, const std::string& name) {
    for (const auto& m : sc.materials)
      if (m.name == name) return;
    std::string list;
    for (const auto& m : sc.materials) append_item(list, m.name);
    throw InputError(s.where(key) + " = \"" + name + "\": no such material; defined: " + list);
  };

  if (const toml::node* n = root.get("interaction")) {
    const toml::array* arr = n->as_array();
    if (!arr || !arr->is_array_of_tables())
      throw InputError(path + line_of(n) + ": 'interaction' must be an array of tables ([[interaction]])");
    for (std::size_t i = 0; i < arr->size(); ++i) {
      Section s(arr->get(i)->as_table(), path, "interaction #" + std::to_string(i + 1));
      InteractionEntry e;
      const auto names = s.strings("materials");
      if (names.size() != 2) throw InputError(s.where("materials") + ": give exactly two material names");
      check_material(s, "materials", names[0]);
      check_material(s, "materials", names[1]);
      e.a = names[0];
      e.b = names[1];
      e.friction = s.non_negative("friction", std::nullopt, "");
      e.restitution = s.in_range("restitution", std::nullopt, 0.05, 1.0, true, false, "");
      e.rolling_friction = s.non_negative("rolling_friction", 0.0, "");
      s.finish();
      sc.interactions.push_back(e);
    }
  }

  {
    Section s(table_of(root, "contact", path), path, "contact");
    sc.rolling_model = s.string("rolling_model", "none", {"none", "cdt", "epsd2"});
    sc.limit_force = s.boolean("limit_force", false);
    sc.overlap_warn_fraction = s.in_range("overlap_warn_fraction", 0.1, 0.0, 1.0, true, false, "");
    s.finish();
  }

  {
    Section s(table_of(root, "box", path), path, "box");
    if (!s.present()) throw InputError(path + ": missing section [box]");
    sc.box.width = s.positive("width", std::nullopt, "m");
    sc.box.thickness = s.positive("thickness", std::nullopt, "m");
    sc.box.height = s.positive("height", std::nullopt, "m");
    sc.box.bottom = s.string("bottom_material", std::nullopt);
    sc.box.left = s.string("left_material", sc.box.bottom);
    sc.box.right = s.string("right_material", sc.box.left);
    sc.box.front = s.string("front_material", std::nullopt);
    sc.box.back = s.string("back_material", sc.box.front);
    for (const char* k : {"bottom_material", "left_material", "right_material", "front_material", "back_material"}) {
      if (s.has(k)) check_material(s, k, s.string(k, std::nullopt));
    }
    s.finish();
  }

  {
    Section s(table_of(root, "grains", path), path, "grains");
    if (!s.present()) throw InputError(path + ": missing section [grains]");
    GrainsSpec& g = sc.grains;
    g.material = s.string("material", std::nullopt);
    check_material(s, "material", g.material);
    g.source = s.string("source", "lattice", {"lattice", "liggghts_dump"});
    if (g.source == "lattice") {
      g.count = static_cast<int>(s.integer("count", std::nullopt, 1, 50'000'000));
      g.diameter_min = s.positive("diameter_min", std::nullopt, "m");
      g.diameter_max = s.positive("diameter_max", std::nullopt, "m");
      if (g.diameter_max < g.diameter_min)
        throw InputError(s.where("diameter_max") + " = " + Section::fmt(g.diameter_max) +
                         ": must be >= diameter_min = " + Section::fmt(g.diameter_min));
      g.lattice_spacing = s.positive("lattice_spacing", 3.75e-3, "m");
      g.insertion_height = s.positive("insertion_height", sc.box.height, "m");
      if (g.insertion_height > sc.box.height)
        throw InputError(s.where("insertion_height") + " = " + Section::fmt(g.insertion_height) +
                         ": the insertion region must lie inside the box (<= [box] height = " +
                         Section::fmt(sc.box.height) + " m)");
      g.velocity_jitter = s.non_negative("velocity_jitter", 0.02, "m/s");
    } else {
      g.dump = s.string("dump", std::nullopt);
      const std::filesystem::path p(g.dump);
      if (p.is_relative()) g.dump = (std::filesystem::path(path).parent_path() / p).lexically_normal().string();
      g.dump_types = s.strings("dump_types");
      if (g.dump_types.empty()) throw InputError(s.where("dump_types") + ": give the material of each LIGGGHTS atom type");
      for (const auto& t : g.dump_types)
        if (t != "-") check_material(s, "dump_types", t);
      g.count = static_cast<int>(s.integer("count", 0, 0, 50'000'000));  // 0 = whatever the dump holds
    }
    s.finish();
  }

  {
    Section s(table_of(root, "time", path), path, "time");
    sc.time.step = s.non_negative("step", 0.0, "s");
    sc.time.rayleigh_fraction = s.in_range("rayleigh_fraction", 0.2, 0.0, 1.0, true, false, "");
    sc.time.warn_fraction = s.in_range("warn_fraction", 0.2, 0.0, 1.0, true, false, "");
    s.finish();
  }
  {
    Section s(table_of(root, "neighbor", path), path, "neighbor");
    sc.skin = s.positive("skin", 1e-3, "m");
    s.finish();
  }
  {
    Section s(table_of(root, "settle", path), path, "settle");
    sc.settle.enabled = s.boolean("enabled", true);
    sc.settle.v_rms_quiet = s.positive("v_rms_quiet", 2e-3, "m/s");
    sc.settle.chunk_steps = s.integer("chunk_steps", 2000, 1, 100'000'000);
    sc.settle.max_chunks = static_cast<int>(s.integer("max_chunks", 60, 1, 1'000'000));
    s.finish();
  }
  {
    Section s(table_of(root, "foundation", path), path, "foundation");
    FoundationScn& f = sc.foundation;
    f.enabled = s.boolean("enabled", s.present());
    if (f.enabled) {
      f.material = s.string("material", std::nullopt);
      check_material(s, "material", f.material);
      f.width = s.positive("width", std::nullopt, "m");
      if (f.width >= sc.box.width)
        throw InputError(s.where("width") + " = " + Section::fmt(f.width) + ": must be < [box] width = " +
                         Section::fmt(sc.box.width) + " m");
      f.height = s.positive("height", 0.01, "m");
      f.y_margin = s.in_range("y_margin", 5e-5, 0.0, 0.5 * sc.box.thickness, false, true, "m");
      f.control = s.string("control", "servo", {"servo", "dead_load"});
      f.mass = s.non_negative("mass", 0.0, "kg");
      if (f.control == "dead_load" && !(f.mass > 0))
        throw InputError(s.where("mass") + " = " + Section::fmt(f.mass) + ": must be > 0 kg when control = \"dead_load\"");
      if (f.control == "servo") {
        f.servo_gain = s.positive("servo_gain", std::nullopt, "m/(s N)");
        f.servo_vmax = s.positive("servo_vmax", 0.05, "m/s");
      }
      f.gap = s.non_negative("gap", 0.5e-3, "m");
    }
    s.finish();
  }
  {
    Section s(table_of(root, "surcharge", path), path, "surcharge");
    sc.surcharge.mode = s.string("mode", s.present() ? "dead_load" : "none", {"dead_load", "beads", "none"});
    if (sc.surcharge.mode != "none") {
      sc.surcharge.pressure = s.non_negative("pressure", std::nullopt, "Pa");
      if (sc.surcharge.mode == "beads") {
        sc.surcharge.bead_material = s.string("bead_material", std::nullopt);
        check_material(s, "bead_material", sc.surcharge.bead_material);
        sc.surcharge.bead_diameter = s.positive("bead_diameter", 2e-3, "m");
        // the bead layer (packing fraction ~0.6) must stay below the foundation's top, or beads spill onto it
        const double rho_b = [&] {
          for (const auto& mm : sc.materials)
            if (mm.name == sc.surcharge.bead_material) return mm.density;
          return 0.0;
        }();
        const double layer = rho_b > 0 ? sc.surcharge.pressure / (sc.gravity * 0.6 * rho_b) : 0.0;
        if (sc.foundation.enabled && layer > 0.8 * sc.foundation.height)
          throw InputError(s.where("pressure") + ": a bead layer about " + Section::fmt(layer) +
                           " m thick would spill over the foundation ([foundation] height = " +
                           Section::fmt(sc.foundation.height) + " m); make the foundation at least " +
                           Section::fmt(layer / 0.8) + " m high");
        if (sc.surcharge.bead_diameter > 0.5 * sc.box.thickness)
          throw InputError(s.where("bead_diameter") + " = " + Section::fmt(sc.surcharge.bead_diameter) +
                           ": must be <= half the box thickness");
      }
      sc.surcharge.relax_steps = static_cast<double>(s.integer("relax_steps", 3000, 0, 100'000'000));
      if (!sc.foundation.enabled) throw InputError(s.where("mode") + ": a surcharge needs a [foundation]");
    }
    s.finish();
  }
  {
    Section s(table_of(root, "loading", path), path, "loading");
    LoadingScn& l = sc.loading;
    l.steps_kPa = s.numbers("steps_kPa");
    l.start_kPa = s.positive("start_kPa", 5.886, "kPa");
    l.fine_step_kPa = s.positive("fine_step_kPa", 0.981, "kPa");
    l.fine_until_kPa = s.positive("fine_until_kPa", 14.715, "kPa");
    l.coarse_step_kPa = s.positive("coarse_step_kPa", 1.962, "kPa");
    l.max_kPa = s.positive("max_kPa", 400.0, "kPa");
    l.surcharge_kPa = s.numbers("surcharge_kPa");
    l.rate_kPa_per_s = s.in_range("rate_kPa_per_s", 0.0, 0.0, 1e7, false, false, "kPa/s");
    for (std::size_t i = 1; i < l.steps_kPa.size(); ++i)
      if (!(l.steps_kPa[i] > l.steps_kPa[i - 1]))
        throw InputError(s.where("steps_kPa") + ": loads must increase; element " + std::to_string(i + 1) + " = " +
                         Section::fmt(l.steps_kPa[i]) + " follows " + Section::fmt(l.steps_kPa[i - 1]));
    for (double v : l.steps_kPa)
      if (!(v > 0)) throw InputError(s.where("steps_kPa") + ": loads must be > 0 kPa");
    s.finish();
  }
  {
    Section s(table_of(root, "hold", path), path, "hold");
    HoldScn& h = sc.hold;
    h.chunk_steps = s.integer("chunk_steps", 250, 1, 100'000'000);
    h.min_chunks = static_cast<int>(s.integer("min_chunks", 3, 1, 1'000'000));
    h.max_chunks = static_cast<int>(s.integer("max_chunks", 60, 1, 1'000'000));
    if (h.max_chunks < h.min_chunks)
      throw InputError(s.where("max_chunks") + ": must be >= min_chunks = " + std::to_string(h.min_chunks));
    h.tolerance = s.positive("tolerance", 1e-6, "m");
    h.relative_tolerance = s.in_range("relative_tolerance", 0.0, 0.0, 1.0, false, true, "");
    h.stop_settlement = s.non_negative("stop_settlement", 0.0, "m");
    s.finish();
  }
  {
    Section s(table_of(root, "failure", path), path, "failure");
    FailureScn& f = sc.failure;
    f.increment_factor = s.in_range("increment_factor", 5.0, 1.0, 1e6, false, false, "");
    f.min_trend_steps = static_cast<int>(s.integer("min_trend_steps", 3, 1, 1000));
    f.force_ratio_min = s.in_range("force_ratio_min", 0.7, 0.0, 1.0, false, false, "");
    f.post_failure_steps = static_cast<int>(s.integer("post_failure_steps", 0, 0, 1000));
    s.finish();
  }
  {
    Section s(table_of(root, "effects", path), path, "effects");
    dem::EffectsSpec& e = sc.effects;
    e.fluid_density = s.in_range("fluid_density", 0.0, 0.0, 3000.0, false, false, "kg/m^3");
    e.fluid_viscosity = s.in_range("fluid_viscosity", 0.0, 0.0, 5.0, false, false, "Pa s");
    const dem::EffectsSpec defaults;
    e.lubrication_min_gap = s.in_range("lubrication_min_gap", defaults.lubrication_min_gap, 0.0, 1e-2, true, false, "m");
    e.lubrication_max_gap = s.in_range("lubrication_max_gap", defaults.lubrication_max_gap, 0.0, 1e-2, false, false, "m");
    e.cohesion_energy_density = s.in_range("cohesion_energy_density", 0.0, 0.0, 1e7, false, false, "J/m^3");
    e.creep_fraction = s.in_range("creep_fraction", 0.0, 0.0, 0.95, false, false, "");
    e.creep_time = s.in_range("creep_time", 0.05, 0.0, 1e6, true, false, "s");
    for (const auto& mat : sc.materials)
      if (mat.name == sc.grains.material && e.fluid_density >= mat.density)
        throw InputError(s.where("fluid_density") + " = " + Section::fmt(e.fluid_density) + ": the grains (" + mat.name +
                         ", " + Section::fmt(mat.density) + " kg/m^3) would float; it must be below their density");
    s.finish();
  }
  {
    Section s(table_of(root, "output", path), path, "output");
    sc.output_dir = s.string("directory", "results/" + sc.name);
    s.finish();
  }
  // every material pair in use needs an interaction
  std::set<std::string> used = {sc.grains.material, sc.box.bottom, sc.box.left, sc.box.right, sc.box.front, sc.box.back};
  if (sc.foundation.enabled) used.insert(sc.foundation.material);
  for (const auto& t : sc.grains.dump_types)
    if (t != "-") used.insert(t);
  std::vector<std::string> movers = {sc.grains.material};
  if (sc.surcharge.mode == "beads") {
    used.insert(sc.surcharge.bead_material);
    movers.push_back(sc.surcharge.bead_material);
  }
  for (const auto& gm : movers)
    for (const auto& other : used) {
      bool found = false;
      for (const auto& e : sc.interactions)
        found = found || (e.a == gm && e.b == other) || (e.b == gm && e.a == other);
      if (!found)
        throw InputError(path + ": no [[interaction]] for materials [\"" + gm + "\", \"" + other +
                         "\"]; add friction and restitution for that pair");
    }
  return sc;
}

Scenario load_scenario(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open scenario file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_scenario(ss.str(), path);
}

}  // namespace demlab::scn
