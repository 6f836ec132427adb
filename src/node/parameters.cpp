#include "helix_rod/ros/parameters.h"

#include <ros/console.h>

#include <algorithm>
#include <cstdlib>
#include <type_traits>
#include <vector>

namespace helix_rod {

namespace {

template <class T>
bool readParam(const ros::NodeHandle& nh, const std::string& name, T* value) {
  if (!nh.hasParam(name)) return true;  // keep the built-in default
  if (!nh.getParam(name, *value)) {
    ROS_ERROR("helix_rod: parameter ~%s has the wrong type", name.c_str());
    return false;
  }
  return true;
}

/// Doubles also accept a string that is a complete number: YAML 1.1 reads 3.89e9 (without a sign) as a string.
template <>
bool readParam<double>(const ros::NodeHandle& nh, const std::string& name, double* value) {
  if (!nh.hasParam(name)) return true;
  if (nh.getParam(name, *value)) return true;
  std::string text;
  if (nh.getParam(name, text)) {
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (end != text.c_str() && *end == '\0') {
      *value = v;
      return true;
    }
  }
  ROS_ERROR("helix_rod: parameter ~%s has the wrong type (a number is expected)", name.c_str());
  return false;
}

struct Reader {
  const ros::NodeHandle& nh;
  bool ok = true;
  template <class T>
  void operator()(const core::ParameterSpec& s, T& v) {
    ok = readParam(nh, s.name, &v) && ok;
  }
};

/// The HelixRodConfig field of the parameter @p name of type T (null if there is none).
template <class T>
T HelixRodConfig::*configField(const std::string& name) {
  for (const auto& d : HelixRodConfig::__getParamDescriptions__())
    if (d->name == name)
      if (const auto* f = dynamic_cast<const HelixRodConfig::ParamDescription<T>*>(d.get())) return f->field;
  return nullptr;
}

/// Copies the live parameters between NodeParameters and HelixRodConfig (lists are never live).
template <bool kToConfig>
struct ConfigCopy {
  std::conditional_t<kToConfig, HelixRodConfig*, const HelixRodConfig*> config;
  template <class T>
  void operator()(const core::ParameterSpec& s, T& v) {
    if constexpr (!std::is_same_v<std::decay_t<T>, std::vector<double>>) {
      using Field = std::decay_t<T>;
      if (s.level == 0) return;
      if (Field HelixRodConfig::*f = configField<Field>(s.name)) {
        if constexpr (kToConfig)
          config->*f = v;
        else
          v = config->*f;
      }
    }
  }
};

/// The live rows as "name type level" lines.
struct LiveRows {
  std::vector<std::string> rows;
  static const char* type(bool) { return "bool"; }
  static const char* type(int) { return "int"; }
  static const char* type(double) { return "double"; }
  static const char* type(const std::string&) { return "str"; }
  static const char* type(const std::vector<double>&) { return "list"; }
  template <class T>
  void operator()(const core::ParameterSpec& s, const T& v) {
    if (s.level != 0) rows.push_back(std::string(s.name) + " " + type(v) + " " + std::to_string(s.level));
  }
};

}  // namespace

bool readParameters(const ros::NodeHandle& nh, core::NodeParameters* p) {
  Reader reader{nh};
  core::forEachParameter(reader, *p);
  if (!reader.ok) return false;
  const std::string why = core::validateParameters(*p);
  if (!why.empty()) {
    ROS_ERROR("helix_rod: %s", why.c_str());
    return false;
  }
  return true;
}

void toConfig(const core::NodeParameters& p, HelixRodConfig* c) {
  ConfigCopy<true> copy{c};
  core::forEachParameter(copy, p);
}

void fromConfig(const HelixRodConfig& c, core::NodeParameters* p) {
  ConfigCopy<false> copy{&c};
  core::forEachParameter(copy, *p);
}

std::string compareWithConfig() {
  LiveRows table;
  const core::NodeParameters defaults;
  core::forEachParameter(table, defaults);
  std::vector<std::string> cfg;
  for (const auto& d : HelixRodConfig::__getParamDescriptions__())
    cfg.push_back(d->name + " " + d->type + " " + std::to_string(d->level));
  std::string diff;
  for (const std::string& r : table.rows)
    if (std::find(cfg.begin(), cfg.end(), r) == cfg.end()) diff += "table row '" + r + "' is not in the cfg; ";
  for (const std::string& r : cfg)
    if (std::find(table.rows.begin(), table.rows.end(), r) == table.rows.end())
      diff += "cfg parameter '" + r + "' is not in the tables; ";
  return diff;
}

}  // namespace helix_rod
