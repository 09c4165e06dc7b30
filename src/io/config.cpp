#include "io/config.h"

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <vector>

#include "common/suggest.h"
#include "io/atomic_file.h"

namespace glass {

struct ConfigNode::Impl {
  nlohmann::json j = nlohmann::json::object();
  std::string where;
  std::set<std::string> read;
  std::vector<std::string> known;  // every key a reader asked for, present or not (suggestions)
  std::map<std::string, std::shared_ptr<Impl>> sections;
};

ConfigNode::ConfigNode() : impl_(std::make_shared<Impl>()) {}
ConfigNode::~ConfigNode() = default;
ConfigNode::ConfigNode(const ConfigNode& o) : impl_(o.impl_) {}
ConfigNode& ConfigNode::operator=(const ConfigNode& o) {
  impl_ = o.impl_;
  return *this;
}

Result<ConfigNode> ConfigNode::Parse(const std::string& text, const std::string& origin) {
  ConfigNode n;
  n.impl_->where = origin;
  try {
    n.impl_->j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    return ParseError(origin + ": not valid JSON: " + e.what());
  } catch (const nlohmann::json::exception& e) {  // e.g. a number beyond double (1e400)
    return ParseError(origin + ": " + e.what());
  }
  if (!n.impl_->j.is_object()) return ParseError(origin + ": expected a JSON object at top level");
  return n;
}

Result<ConfigNode> ConfigNode::ReadFile(const std::string& path) {
  Result<std::string> text = ReadFileToString(path);
  if (!text.ok()) return text.status();
  return Parse(*text, path);
}

const std::string& ConfigNode::where() const { return impl_->where; }

Result<ConfigNode> ConfigNode::Section(const std::string& key) {
  auto it = impl_->sections.find(key);
  if (it != impl_->sections.end()) {
    ConfigNode n;
    n.impl_ = it->second;
    return n;
  }
  ConfigNode n;
  n.impl_->where = impl_->where + (impl_->where.find(": ") == std::string::npos ? ": " : ".") + key;
  impl_->known.push_back(key);
  if (impl_->j.contains(key)) {
    impl_->read.insert(key);
    if (!impl_->j[key].is_object()) return InvalidArgument(n.where() + ": expected an object");
    n.impl_->j = impl_->j[key];
  }
  impl_->sections[key] = n.impl_;
  return n;
}

void ConfigNode::SetSection(const std::string& key, const ConfigNode& section) {
  impl_->sections[key] = section.impl_;
}

namespace {

// Reads j[key] as T if present; error text names the key and the expected type.
template <typename T, typename Check>
Status ReadTyped(const nlohmann::json& j, const std::string& where, std::set<std::string>* read,
                 std::vector<std::string>* known, const std::string& key, T* value, Check is_type, const char* type_name) {
  known->push_back(key);
  if (!j.contains(key)) return Status::Ok();
  read->insert(key);
  const nlohmann::json& v = j.at(key);
  if (!is_type(v))
    return InvalidArgument(where + ": key '" + key + "' must be " + type_name + ", got " +
                           v.dump());
  *value = v.get<T>();
  return Status::Ok();
}

}  // namespace

Status ConfigNode::Read(const std::string& key, double* value) {
  return ReadTyped(
      impl_->j, impl_->where, &impl_->read, &impl_->known, key, value,
      [](const nlohmann::json& v) { return v.is_number(); }, "a number");
}
Status ConfigNode::Read(const std::string& key, int64_t* value) {
  return ReadTyped(
      impl_->j, impl_->where, &impl_->read, &impl_->known, key, value,
      [](const nlohmann::json& v) { return v.is_number_integer(); }, "an integer");
}
Status ConfigNode::Read(const std::string& key, int* value) {
  int64_t v = *value;
  GLASS_RETURN_IF_ERROR(Read(key, &v));
  if (v < INT32_MIN || v > INT32_MAX)
    return InvalidArgument(impl_->where + ": key '" + key + "' is out of range");
  *value = static_cast<int>(v);
  return Status::Ok();
}
Status ConfigNode::Read(const std::string& key, bool* value) {
  return ReadTyped(
      impl_->j, impl_->where, &impl_->read, &impl_->known, key, value,
      [](const nlohmann::json& v) { return v.is_boolean(); }, "true or false");
}
Status ConfigNode::Read(const std::string& key, std::string* value) {
  return ReadTyped(
      impl_->j, impl_->where, &impl_->read, &impl_->known, key, value,
      [](const nlohmann::json& v) { return v.is_string(); }, "a string");
}
Status ConfigNode::Read(const std::string& key, std::vector<int64_t>* value) {
  return ReadTyped(
      impl_->j, impl_->where, &impl_->read, &impl_->known, key, value,
      [](const nlohmann::json& v) {
        if (!v.is_array()) return false;
        for (const auto& e : v)
          if (!e.is_number_integer()) return false;
        return true;
      },
      "an array of integers");
}
Status ConfigNode::Read(const std::string& key, std::vector<double>* value) {
  return ReadTyped(
      impl_->j, impl_->where, &impl_->read, &impl_->known, key, value,
      [](const nlohmann::json& v) {
        if (!v.is_array()) return false;
        for (const auto& e : v)
          if (!e.is_number()) return false;
        return true;
      },
      "an array of numbers");
}

void ConfigNode::Write(const std::string& key, double value) { impl_->j[key] = value; }
void ConfigNode::Write(const std::string& key, int64_t value) { impl_->j[key] = value; }
void ConfigNode::Write(const std::string& key, bool value) { impl_->j[key] = value; }
void ConfigNode::Write(const std::string& key, const std::string& value) { impl_->j[key] = value; }
void ConfigNode::Write(const std::string& key, const std::vector<int64_t>& value) {
  impl_->j[key] = value;
}
void ConfigNode::Write(const std::string& key, const std::vector<double>& value) {
  impl_->j[key] = value;
}

Status ConfigNode::CheckAllRead() const {
  for (const auto& [key, value] : impl_->j.items()) {
    (void)value;
    if (!impl_->read.count(key))
      return InvalidArgument(impl_->where + ": unknown key '" + key + "'" +
                             DidYouMean(key, impl_->known));
  }
  for (const auto& [key, section] : impl_->sections) {
    ConfigNode n;
    n.impl_ = section;
    GLASS_RETURN_IF_ERROR(n.CheckAllRead());
  }
  return Status::Ok();
}

std::string ConfigNode::Dump() const {
  nlohmann::json j = impl_->j;
  for (const auto& [key, section] : impl_->sections) {
    ConfigNode n;
    n.impl_ = section;
    j[key] = nlohmann::json::parse(n.Dump());
  }
  return j.dump(2) + "\n";
}

}  // namespace glass
