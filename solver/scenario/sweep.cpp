#include "scenario/sweep.hpp"

#include <charconv>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <toml++/toml.h>

#include "scenario/scenario.hpp"
#include "util/errors.hpp"

namespace demlab::scn {

namespace fs = std::filesystem;

std::uint64_t fnv1a64(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

namespace {

std::string literal_of(const toml::node& n) {
  std::ostringstream os;
  if (auto f = n.as_floating_point()) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, f->get());  // shortest form that reads back exactly
    std::string s(buf, r.ptr);
    if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // stays a float in TOML
    return s;
  }
  if (auto s = n.as_string()) {
    os << toml::value<std::string>(s->get());
  } else {
    n.visit([&](const auto& v) { os << v; });
  }
  return os.str();
}

toml::table parse_literal(const std::string& literal, const std::string& where) {
  try {
    return toml::parse("v = " + literal);
  } catch (const toml::parse_error& e) {
    throw InputError(where + ": '" + literal + "' is not a TOML value");
  }
}

}  // namespace

std::string apply_overrides(const std::string& text, const std::string& where,
                            const std::vector<std::pair<std::string, std::string>>& overrides, const std::string& base_dir) {
  toml::table root;
  try {
    root = toml::parse(text, where);
  } catch (const toml::parse_error& e) {
    throw InputError(where + ": " + std::string(e.description()));
  }
  for (const auto& [key, literal] : overrides) {
    toml::table v = parse_literal(literal, where + ": parameter " + key);
    toml::node& value = *v.get("v");
    const auto dot = key.find('.');
    if (dot == std::string::npos) throw InputError(where + ": parameter '" + key + "' must be section.key or interaction.A/B.key");
    const std::string section = key.substr(0, dot), rest = key.substr(dot + 1);
    if (section == "interaction" || section == "material") {
      const auto d2 = rest.find('.');
      if (d2 == std::string::npos) throw InputError(where + ": parameter '" + key + "': use " + section + ".NAME.key");
      const std::string who = rest.substr(0, d2), field = rest.substr(d2 + 1);
      toml::array* arr = root[section].as_array();
      if (!arr) throw InputError(where + ": parameter '" + key + "': the base scenario has no [[" + section + "]]");
      bool found = false;
      for (auto& e : *arr) {
        toml::table* t = e.as_table();
        if (!t) continue;
        bool match = false;
        if (section == "material") {
          match = t->get("name") && t->get("name")->value<std::string>() == who;
        } else if (auto* m = t->get("materials"); m && m->as_array() && m->as_array()->size() == 2) {
          const auto slash = who.find('/');
          const std::string a = who.substr(0, slash), b = slash == std::string::npos ? "" : who.substr(slash + 1);
          const auto x = (*m->as_array())[0].value<std::string>(), y = (*m->as_array())[1].value<std::string>();
          match = (x == a && y == b) || (x == b && y == a);
        }
        if (match) {
          t->insert_or_assign(field, value);
          found = true;
        }
      }
      if (!found) throw InputError(where + ": parameter '" + key + "': no [[" + section + "]] entry for '" + who + "' in the base scenario");
    } else {
      toml::node* s = root.get(section);
      if (!s) {
        root.insert(section, toml::table{});
        s = root.get(section);
      }
      if (!s->as_table()) throw InputError(where + ": parameter '" + key + "': [" + section + "] is not a table");
      s->as_table()->insert_or_assign(rest, value);
    }
  }
  // the resolved scenario lives elsewhere: make its file references absolute
  if (auto* g = root["grains"].as_table())
    if (auto d = g->get("dump"); d && d->as_string()) {
      const fs::path p(d->as_string()->get());
      if (p.is_relative()) g->insert_or_assign("dump", (fs::path(base_dir) / p).lexically_normal().string());
    }
  std::ostringstream os;
  os << root << "\n";
  return os.str();
}

Sweep load_sweep(const std::string& path, const std::string& physics) {
  Sweep sw;
  sw.path = path;
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << path << ":" << e.source().begin.line << ": " << e.description();
    throw InputError(os.str());
  } catch (const std::exception& e) {
    throw InputError(path + ": cannot read the sweep file");
  }
  for (const auto& [k, v] : root)
    if (k.str() != "sweep" && k.str() != "parameter")
      throw InputError(path + ": unknown section '" + std::string(k.str()) + "'; known: sweep, parameter");
  const toml::table* s = root["sweep"].as_table();
  if (!s) throw InputError(path + ": missing [sweep]");
  for (const auto& [k, v] : *s)
    if (k.str() != "name" && k.str() != "base" && k.str() != "combine" && k.str() != "settlement_at_kPa")
      throw InputError(path + ": [sweep] unknown key '" + std::string(k.str()) + "'; known: name, base, combine, settlement_at_kPa");
  sw.name = s->get("name") ? s->get("name")->value<std::string>().value_or("") : fs::path(path).stem().string();
  if (sw.name.empty()) throw InputError(path + ": [sweep] name must be a string");
  const auto base = s->get("base") ? s->get("base")->value<std::string>() : std::nullopt;
  if (!base) throw InputError(path + ": [sweep] base = \"SCENARIO.toml\" is required");
  sw.base_path = (fs::path(path).parent_path() / *base).lexically_normal().string();
  sw.combine = s->get("combine") ? s->get("combine")->value<std::string>().value_or("?") : "grid";
  if (sw.combine != "grid" && sw.combine != "zip")
    throw InputError(path + ": [sweep] combine = '" + sw.combine + "'; allowed: grid, zip");
  if (auto* a = s->get("settlement_at_kPa")) {
    if (!a->as_array()) throw InputError(path + ": [sweep] settlement_at_kPa must be a list of loads in kPa");
    for (auto& x : *a->as_array()) {
      const auto v = x.value<double>();
      if (!v) throw InputError(path + ": [sweep] settlement_at_kPa must hold numbers");
      sw.settlement_at_kPa.push_back(*v);
    }
  }
  const toml::array* params = root["parameter"].as_array();
  if (!params || params->empty()) throw InputError(path + ": at least one [[parameter]] (key, values) is required");
  for (const auto& p : *params) {
    const toml::table* t = p.as_table();
    if (!t) throw InputError(path + ": [[parameter]] entries must be tables");
    for (const auto& [k, v] : *t)
      if (k.str() != "key" && k.str() != "values" && k.str() != "label")
        throw InputError(path + ": [[parameter]] unknown key '" + std::string(k.str()) + "'; known: key, values, label");
    SweepParameter sp;
    sp.key = t->get("key") ? t->get("key")->value<std::string>().value_or("") : "";
    if (sp.key.empty()) throw InputError(path + ": [[parameter]] needs key = \"section.key\"");
    sp.label = t->get("label") ? t->get("label")->value<std::string>().value_or(sp.key) : sp.key;
    const toml::array* vals = t->get("values") ? t->get("values")->as_array() : nullptr;
    if (!vals || vals->empty()) throw InputError(path + ": [[parameter]] " + sp.key + ": values must be a non-empty list");
    for (const auto& v : *vals) sp.values.push_back(literal_of(v));
    sw.parameters.push_back(std::move(sp));
  }
  std::ifstream bf(sw.base_path);
  if (!bf) throw InputError(path + ": [sweep] base '" + sw.base_path + "' cannot be read");
  std::stringstream bss;
  bss << bf.rdbuf();
  const std::string base_text = bss.str();
  load_scenario(sw.base_path);  // the base itself must be valid

  // the parameter sets
  std::vector<std::vector<std::size_t>> sets;
  if (sw.combine == "zip") {
    const std::size_t n = sw.parameters[0].values.size();
    for (const auto& p : sw.parameters)
      if (p.values.size() != n) throw InputError(path + ": combine = \"zip\" needs equally long value lists (" + p.key + ")");
    for (std::size_t i = 0; i < n; ++i) sets.emplace_back(sw.parameters.size(), i);
  } else {
    sets.emplace_back();
    for (const auto& p : sw.parameters) {
      std::vector<std::vector<std::size_t>> next;
      for (const auto& s0 : sets)
        for (std::size_t i = 0; i < p.values.size(); ++i) {
          auto s1 = s0;
          s1.push_back(i);
          next.push_back(std::move(s1));
        }
      sets = std::move(next);
    }
  }
  const std::string base_dir = fs::path(sw.base_path).parent_path().string();
  for (const auto& set : sets) {
    SweepCase c;
    std::vector<std::pair<std::string, std::string>> ov;
    std::string desc;
    for (std::size_t k = 0; k < set.size(); ++k) {
      const auto& p = sw.parameters[k];
      ov.emplace_back(p.key, p.values[set[k]]);
      c.assignment.emplace_back(p.label, p.values[set[k]]);
      desc += (desc.empty() ? "" : ", ") + p.label + " = " + p.values[set[k]];
    }
    const std::string where = path + " (case " + desc + ")";
    c.scenario_text = apply_overrides(base_text, where, ov, base_dir);
    try {
      parse_scenario(c.scenario_text, sw.base_path);
    } catch (const InputError& e) {
      throw InputError(where + ": " + e.what());
    }
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(fnv1a64(physics + "\n" + c.scenario_text)));
    c.id = sw.name + "-" + hex;
    sw.cases.push_back(std::move(c));
  }
  return sw;
}

}  // namespace demlab::scn
