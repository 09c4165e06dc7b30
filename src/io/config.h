// Config files shared by every glass command: one JSON object with a section per layer
// ({"vae": {…}, "train": {…}, "augment": {…}}). Every key is validated: an unknown key, a wrong
// type or a bad value is an error naming the file and the key path ("train.epochs").
//
// Options structs declare their fields once, in a `template <class V> void VisitFields(V& v)`
// member calling v.Field("name", member, "comment"); ReadConfig and WriteConfig walk that list, so
// reading, writing the resolved config and the documentation cannot drift apart.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/enum_names.h"
#include "common/status.h"

namespace glass {

// A JSON object (pimpl over nlohmann::json) that remembers which keys were read.
class ConfigNode {
 public:
  ConfigNode();  // an empty object
  ~ConfigNode();
  ConfigNode(const ConfigNode&);
  ConfigNode& operator=(const ConfigNode&);

  // Parses a file holding one JSON object; `origin` (the path) prefixes every error.
  static Result<ConfigNode> ReadFile(const std::string& path);
  static Result<ConfigNode> Parse(const std::string& text, const std::string& origin);

  // The object under `key` (an empty object when absent); error if it is not an object.
  Result<ConfigNode> Section(const std::string& key);
  // Replaces or adds a section.
  void SetSection(const std::string& key, const ConfigNode& section);

  // Typed reads: absent keys leave *value unchanged; a present key of the wrong type is an error.
  Status Read(const std::string& key, double* value);
  Status Read(const std::string& key, int64_t* value);
  Status Read(const std::string& key, int* value);
  Status Read(const std::string& key, bool* value);
  Status Read(const std::string& key, std::string* value);
  Status Read(const std::string& key, std::vector<int64_t>* value);
  Status Read(const std::string& key, std::vector<double>* value);

  void Write(const std::string& key, double value);
  void Write(const std::string& key, int64_t value);
  void Write(const std::string& key, int value) { Write(key, static_cast<int64_t>(value)); }
  void Write(const std::string& key, bool value);
  void Write(const std::string& key, const std::string& value);
  void Write(const std::string& key, const std::vector<int64_t>& value);
  void Write(const std::string& key, const std::vector<double>& value);

  // Error naming the first key of this node (and of sections read through it) never read.
  Status CheckAllRead() const;
  // Pretty JSON (2-space indent), doubles round-trip exactly.
  std::string Dump() const;
  // Path of this node for messages: "file.json: train".
  const std::string& where() const;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

namespace config_detail {

struct Reader {
  ConfigNode& node;
  Status status;
  template <typename T>
  void Field(const char* name, T& member, const char* /*comment*/) {
    if (status.ok()) status = node.Read(name, &member);
  }
  template <typename E>
  void Enum(const char* name, E& member, const EnumNames<E>& names, const char* /*comment*/) {
    std::string text;
    if (!status.ok() || !(status = node.Read(name, &text)).ok() || text.empty()) return;
    std::string valid;
    if (FindEnum(text, names, &member, &valid)) return;
    status =
        InvalidArgument(node.where() + ": " + name + " = '" + text + "' is not one of " + valid);
  }
};

struct Writer {
  ConfigNode* node;
  template <typename T>
  void Field(const char* name, const T& member, const char* /*comment*/) {
    node->Write(name, member);
  }
  template <typename E>
  void Enum(const char* name, const E& member, const EnumNames<E>& names, const char*) {
    for (const auto& [n, e] : names)
      if (member == e) node->Write(name, std::string(n));
  }
};

}  // namespace config_detail

// Reads the fields an options struct declares through VisitFields from `node`.
template <typename Options>
Status ReadConfig(ConfigNode& node, Options* options) {
  config_detail::Reader reader{node, Status::Ok()};
  options->VisitFields(reader);
  return reader.status;
}

// Writes every declared field of `options` to `node`.
template <typename Options>
void WriteConfig(const Options& options, ConfigNode* node) {
  config_detail::Writer writer{node};
  Options copy = options;  // VisitFields is one non-const list for reading and writing
  copy.VisitFields(writer);
}

}  // namespace glass
