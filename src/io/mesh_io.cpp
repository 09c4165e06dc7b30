#include "io/mesh_io.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string_view>

#include "common/format.h"
#include "io/atomic_file.h"

namespace glass {

namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

// Splits text into lines and whitespace-separated tokens without allocating per token.
class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {}
  // Next line (without its newline); false at end of text.
  bool Next(std::string_view* line) {
    if (pos_ >= text_.size()) return false;
    size_t end = text_.find('\n', pos_);
    if (end == std::string_view::npos) end = text_.size();
    *line = text_.substr(pos_, end - pos_);
    pos_ = end + 1;
    ++line_number_;
    return true;
  }
  int line_number() const { return line_number_; }
  size_t position() const { return pos_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  int line_number_ = 0;
};

// Splits a line into tokens.
void Tokenize(std::string_view line, std::vector<std::string_view>* tokens) {
  tokens->clear();
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && IsSpace(line[i])) ++i;
    size_t j = i;
    while (j < line.size() && !IsSpace(line[j])) ++j;
    if (j > i) tokens->push_back(line.substr(i, j - i));
    i = j;
  }
}

bool ParseDouble(std::string_view tok, double* out) {
  // from_chars rejects a leading '+', which some exporters write.
  if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
  auto r = std::from_chars(tok.data(), tok.data() + tok.size(), *out);
  if (r.ec == std::errc::result_out_of_range) {
    // Denormal or overflowing literal: fall back to strtod's IEEE behaviour (inf / tiny values).
    *out = std::strtod(std::string(tok).c_str(), nullptr);
    return true;
  }
  if (r.ec != std::errc() || r.ptr != tok.data() + tok.size()) {
    // from_chars does not accept "nan"/"inf" spelled with a sign or other spellings strtod takes.
    std::string s(tok);
    char* end = nullptr;
    *out = std::strtod(s.c_str(), &end);
    return end == s.c_str() + s.size() && !s.empty();
  }
  return true;
}

bool ParseInt(std::string_view tok, long long* out) {
  if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
  auto r = std::from_chars(tok.data(), tok.data() + tok.size(), *out);
  return r.ec == std::errc() && r.ptr == tok.data() + tok.size();
}

std::string At(const std::string& path, int line) {
  return path + ":" + std::to_string(line) + ": ";
}

// Faces as read, before triangulation: corner lists.
struct RawMesh {
  std::vector<std::array<double, 3>> vertices;
  std::vector<int> face_offsets{0};  // CSR offsets into face_corners
  std::vector<long long> face_corners;
  std::vector<int> face_lines;  // line number (text formats) or face number (binary), for messages
};

Result<Mesh> Finish(const std::string& path, const RawMesh& raw, const ReadMeshOptions& options,
                    std::vector<std::string>* warnings) {
  const long long nv = static_cast<long long>(raw.vertices.size());
  const size_t nfaces = raw.face_offsets.size() - 1;
  if (nv == 0 && nfaces == 0) return ParseError(path + ": file holds no vertices and no faces");
  if (nv == 0) return ParseError(path + ": file holds faces but no vertices");
  Mesh mesh;
  mesh.V.resize(nv, 3);
  for (long long i = 0; i < nv; ++i)
    for (int c = 0; c < 3; ++c) mesh.V(i, c) = raw.vertices[i][c];
  std::vector<std::array<int, 3>> tris;
  tris.reserve(nfaces);
  for (size_t f = 0; f < nfaces; ++f) {
    const int b = raw.face_offsets[f], e = raw.face_offsets[f + 1];
    const int n = e - b;
    const std::string where = raw.face_lines[f] > 0 ? At(path, raw.face_lines[f])
                                                    : path + ": face " + std::to_string(f) + ": ";
    if (n < 3) return ParseError(where + "face with " + std::to_string(n) + " corners (needs 3)");
    for (int k = b; k < e; ++k) {
      const long long idx = raw.face_corners[k];
      if (idx < 0 || idx >= nv)
        return ParseError(where + "face index " + std::to_string(idx) + " out of range [0, " +
                          std::to_string(nv) + ")");
    }
    if (n > 3 && !options.triangulate)
      return ParseError(
          where + "non-triangle face with " + std::to_string(n) + " corners (face " +
          std::to_string(f) +
          "); glass needs triangle meshes: triangulate the polygons first (glass decimate "
          "--triangulate fans them while decimating; ReadMeshOptions::triangulate in "
          "the library)");
    for (int k = b + 1; k + 1 < e; ++k)
      tris.push_back({static_cast<int>(raw.face_corners[b]), static_cast<int>(raw.face_corners[k]),
                      static_cast<int>(raw.face_corners[k + 1])});
  }
  mesh.F.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (size_t f = 0; f < tris.size(); ++f)
    for (int c = 0; c < 3; ++c) mesh.F(f, c) = tris[f][c];
  GLASS_RETURN_IF_ERROR(ValidateMesh(mesh, path, warnings));
  return mesh;
}

// ---------------------------------------------------------------------------------------- OBJ
Result<Mesh> ReadObj(const std::string& path, std::string_view text, const ReadMeshOptions& opt,
                     std::vector<std::string>* warnings) {
  RawMesh raw;
  LineReader lines(text);
  std::string_view line;
  std::vector<std::string_view> tok;
  while (lines.Next(&line)) {
    Tokenize(line, &tok);
    if (tok.empty() || tok[0][0] == '#') continue;
    if (tok[0] == "v") {
      if (tok.size() < 4)
        return ParseError(At(path, lines.line_number()) + "vertex needs 3 coordinates");
      std::array<double, 3> p;
      for (int c = 0; c < 3; ++c)
        if (!ParseDouble(tok[c + 1], &p[c]))
          return ParseError(At(path, lines.line_number()) + "bad coordinate '" +
                            std::string(tok[c + 1]) + "'");
      raw.vertices.push_back(p);
    } else if (tok[0] == "f") {
      for (size_t k = 1; k < tok.size(); ++k) {
        std::string_view t = tok[k];
        t = t.substr(0, t.find('/'));  // v/vt/vn: only the position index matters
        long long idx;
        if (!ParseInt(t, &idx) || idx == 0)
          return ParseError(At(path, lines.line_number()) + "bad face index '" +
                            std::string(tok[k]) + "'");
        // OBJ indices are 1-based; negative ones count back from the last vertex read so far.
        idx = idx > 0 ? idx - 1 : static_cast<long long>(raw.vertices.size()) + idx;
        raw.face_corners.push_back(idx);
      }
      raw.face_offsets.push_back(static_cast<int>(raw.face_corners.size()));
      raw.face_lines.push_back(lines.line_number());
    }
    // Other statements (vt, vn, g, o, s, usemtl, mtllib, l, ...) carry nothing glass uses.
  }
  return Finish(path, raw, opt, warnings);
}

// ---------------------------------------------------------------------------------------- OFF
Result<Mesh> ReadOff(const std::string& path, std::string_view text, const ReadMeshOptions& opt,
                     std::vector<std::string>* warnings) {
  RawMesh raw;
  LineReader lines(text);
  std::string_view line;
  std::vector<std::string_view> tok;
  // Next non-empty, non-comment line, tokenised.
  auto next = [&]() -> bool {
    while (lines.Next(&line)) {
      size_t hash = line.find('#');
      if (hash != std::string_view::npos) line = line.substr(0, hash);
      Tokenize(line, &tok);
      if (!tok.empty()) return true;
    }
    return false;
  };
  if (!next()) return ParseError(path + ": empty OFF file");
  std::string_view key = tok[0];
  // OFF, COFF, NOFF, CNOFF, STOFF...: variants with extra per-vertex values, ignored here.
  if (key.size() < 3 || key.substr(key.size() - 3) != "OFF")
    return ParseError(At(path, lines.line_number()) + "missing OFF header");
  std::vector<std::string_view> counts(tok.begin() + 1, tok.end());
  if (counts.empty()) {
    if (!next()) return ParseError(path + ": missing vertex/face counts");
    counts = tok;
  }
  long long nv, nf;
  if (counts.size() < 2 || !ParseInt(counts[0], &nv) || !ParseInt(counts[1], &nf) || nv < 0 ||
      nf < 0)
    return ParseError(At(path, lines.line_number()) + "bad vertex/face counts");
  // Counts against the file's size before anything is reserved: a vertex line needs at least
  // "0 0 0\n", a face line "0\n".
  const unsigned long long rest = text.size() - std::min(lines.position(), text.size());
  if (static_cast<unsigned long long>(nv) > rest / 6 ||
      static_cast<unsigned long long>(nf) > rest / 2)
    return ParseError(path + ": the header claims " + std::to_string(nv) + " vertices and " +
                      std::to_string(nf) + " faces, more than the " + std::to_string(rest) +
                      " bytes after it can hold");
  raw.vertices.reserve(nv);
  for (long long i = 0; i < nv; ++i) {
    if (!next())
      return ParseError(path + ": file ends after " + std::to_string(i) + " of " +
                        std::to_string(nv) + " vertices");
    if (tok.size() < 3)
      return ParseError(At(path, lines.line_number()) + "vertex needs 3 coordinates");
    std::array<double, 3> p;
    for (int c = 0; c < 3; ++c)
      if (!ParseDouble(tok[c], &p[c]))
        return ParseError(At(path, lines.line_number()) + "bad coordinate '" + std::string(tok[c]) +
                          "'");
    raw.vertices.push_back(p);
  }
  for (long long f = 0; f < nf; ++f) {
    if (!next())
      return ParseError(path + ": file ends after " + std::to_string(f) + " of " +
                        std::to_string(nf) + " faces");
    long long n;
    if (!ParseInt(tok[0], &n) || n < 0 || static_cast<size_t>(n) + 1 > tok.size())
      return ParseError(At(path, lines.line_number()) + "bad face line");
    for (long long k = 0; k < n; ++k) {
      long long idx;
      if (!ParseInt(tok[k + 1], &idx))
        return ParseError(At(path, lines.line_number()) + "bad face index '" +
                          std::string(tok[k + 1]) + "'");
      raw.face_corners.push_back(idx);
    }
    raw.face_offsets.push_back(static_cast<int>(raw.face_corners.size()));
    raw.face_lines.push_back(lines.line_number());
  }
  return Finish(path, raw, opt, warnings);
}

// ---------------------------------------------------------------------------------------- PLY
enum class PlyType { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kFloat32, kFloat64, kBad };

PlyType PlyTypeFromName(std::string_view s) {
  if (s == "char" || s == "int8") return PlyType::kInt8;
  if (s == "uchar" || s == "uint8") return PlyType::kUInt8;
  if (s == "short" || s == "int16") return PlyType::kInt16;
  if (s == "ushort" || s == "uint16") return PlyType::kUInt16;
  if (s == "int" || s == "int32") return PlyType::kInt32;
  if (s == "uint" || s == "uint32") return PlyType::kUInt32;
  if (s == "float" || s == "float32") return PlyType::kFloat32;
  if (s == "double" || s == "float64") return PlyType::kFloat64;
  return PlyType::kBad;
}

int PlyTypeSize(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUInt8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUInt16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUInt32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
    case PlyType::kBad:
      break;
  }
  return 0;
}

struct PlyProperty {
  std::string name;
  bool is_list = false;
  PlyType count_type = PlyType::kBad;  // lists only
  PlyType type = PlyType::kBad;
};

struct PlyElement {
  std::string name;
  long long count = 0;
  std::vector<PlyProperty> properties;
};

// Reads binary scalars with the file's byte order.
class BinaryCursor {
 public:
  BinaryCursor(std::string_view data, bool big_endian) : data_(data), big_(big_endian) {}
  bool Read(PlyType t, double* out) {
    const int n = PlyTypeSize(t);
    if (pos_ + n > data_.size()) return false;
    unsigned char b[8];
    std::memcpy(b, data_.data() + pos_, n);
    pos_ += n;
    if (big_) std::reverse(b, b + n);
    switch (t) {
      case PlyType::kInt8:
        *out = static_cast<int8_t>(b[0]);
        break;
      case PlyType::kUInt8:
        *out = b[0];
        break;
      case PlyType::kInt16: {
        int16_t v;
        std::memcpy(&v, b, 2);
        *out = v;
        break;
      }
      case PlyType::kUInt16: {
        uint16_t v;
        std::memcpy(&v, b, 2);
        *out = v;
        break;
      }
      case PlyType::kInt32: {
        int32_t v;
        std::memcpy(&v, b, 4);
        *out = v;
        break;
      }
      case PlyType::kUInt32: {
        uint32_t v;
        std::memcpy(&v, b, 4);
        *out = v;
        break;
      }
      case PlyType::kFloat32: {
        float v;
        std::memcpy(&v, b, 4);
        *out = v;
        break;
      }
      case PlyType::kFloat64: {
        double v;
        std::memcpy(&v, b, 8);
        *out = v;
        break;
      }
      case PlyType::kBad:
        return false;
    }
    return true;
  }

 private:
  std::string_view data_;
  bool big_;
  size_t pos_ = 0;
};

Result<Mesh> ReadPly(const std::string& path, std::string_view text, const ReadMeshOptions& opt,
                     std::vector<std::string>* warnings) {
  LineReader lines(text);
  std::string_view line;
  std::vector<std::string_view> tok;
  if (!lines.Next(&line)) return ParseError(path + ": empty PLY file");
  Tokenize(line, &tok);
  if (tok.size() != 1 || tok[0] != "ply") return ParseError(path + ": missing 'ply' magic line");
  enum class Encoding { kAscii, kBinaryLE, kBinaryBE, kUnknown } encoding = Encoding::kUnknown;
  std::vector<PlyElement> elements;
  bool ended = false;
  while (lines.Next(&line)) {
    Tokenize(line, &tok);
    if (tok.empty()) continue;
    const std::string where = At(path, lines.line_number());
    if (tok[0] == "comment" || tok[0] == "obj_info") continue;
    if (tok[0] == "format") {
      if (tok.size() < 2) return ParseError(where + "bad format line");
      if (tok[1] == "ascii")
        encoding = Encoding::kAscii;
      else if (tok[1] == "binary_little_endian")
        encoding = Encoding::kBinaryLE;
      else if (tok[1] == "binary_big_endian")
        encoding = Encoding::kBinaryBE;
      else
        return ParseError(where + "unknown PLY format '" + std::string(tok[1]) + "'");
    } else if (tok[0] == "element") {
      long long n;
      if (tok.size() != 3 || !ParseInt(tok[2], &n) || n < 0)
        return ParseError(where + "bad element line");
      elements.push_back({std::string(tok[1]), n, {}});
    } else if (tok[0] == "property") {
      if (elements.empty()) return ParseError(where + "property before any element");
      PlyProperty p;
      if (tok.size() == 5 && tok[1] == "list") {
        p.is_list = true;
        p.count_type = PlyTypeFromName(tok[2]);
        p.type = PlyTypeFromName(tok[3]);
        p.name = std::string(tok[4]);
        if (p.count_type == PlyType::kBad || p.type == PlyType::kBad)
          return ParseError(where + "unknown property type");
      } else if (tok.size() == 3) {
        p.type = PlyTypeFromName(tok[1]);
        p.name = std::string(tok[2]);
        if (p.type == PlyType::kBad)
          return ParseError(where + "unknown property type '" + std::string(tok[1]) + "'");
      } else {
        return ParseError(where + "bad property line");
      }
      elements.back().properties.push_back(p);
    } else if (tok[0] == "end_header") {
      ended = true;
      break;
    } else {
      return ParseError(where + "unexpected header keyword '" + std::string(tok[0]) + "'");
    }
  }
  if (!ended) return ParseError(path + ": PLY header has no end_header");
  if (encoding == Encoding::kUnknown) return ParseError(path + ": PLY header has no format line");
  // Counts against the body's size before anything is reserved: a record needs at least its
  // scalars' bytes (binary) or two characters per value (ASCII).
  const size_t body_bytes = text.size() - std::min(lines.position(), text.size());
  for (const PlyElement& el : elements) {
    size_t per_record = 0;
    for (const PlyProperty& p : el.properties)
      per_record +=
          encoding == Encoding::kAscii ? 2 : PlyTypeSize(p.is_list ? p.count_type : p.type);
    if (per_record > 0 && static_cast<unsigned long long>(el.count) > body_bytes / per_record)
      return ParseError(path + ": the header claims " + std::to_string(el.count) + " '" + el.name +
                        "' records, more than the " + std::to_string(body_bytes) +
                        " bytes after it can hold");
  }

  RawMesh raw;
  const std::string_view body = text.substr(std::min(lines.position(), text.size()));
  BinaryCursor bin(body, encoding == Encoding::kBinaryBE);
  LineReader body_lines(body);
  const int header_lines = lines.line_number();
  std::vector<std::string_view> values;  // ASCII: the tokens of the current line
  size_t next_value = 0;
  int value_line = 0;
  // Next scalar of the body in either encoding.
  auto read_value = [&](PlyType t, double* out) -> bool {
    if (encoding != Encoding::kAscii) return bin.Read(t, out);
    while (next_value >= values.size()) {
      std::string_view l;
      if (!body_lines.Next(&l)) return false;
      Tokenize(l, &values);
      next_value = 0;
      value_line = header_lines + body_lines.line_number();
    }
    return ParseDouble(values[next_value++], out);
  };
  auto where = [&]() { return encoding == Encoding::kAscii ? At(path, value_line) : path + ": "; };
  bool have_vertices = false;
  for (const PlyElement& el : elements) {
    const bool is_vertex = el.name == "vertex";
    const bool is_face = el.name == "face";
    int ix = -1, iy = -1, iz = -1, iface = -1;
    for (int k = 0; k < static_cast<int>(el.properties.size()); ++k) {
      const auto& p = el.properties[k];
      if (is_vertex && !p.is_list) {
        if (p.name == "x") ix = k;
        if (p.name == "y") iy = k;
        if (p.name == "z") iz = k;
      }
      if (is_face && p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index"))
        iface = k;
    }
    if (is_vertex && (ix < 0 || iy < 0 || iz < 0))
      return ParseError(path + ": PLY vertex element lacks x, y or z");
    if (is_face && iface < 0)
      return ParseError(path + ": PLY face element lacks a vertex_indices list");
    if (is_vertex) {
      raw.vertices.reserve(el.count);
      have_vertices = true;
    }
    for (long long r = 0; r < el.count; ++r) {
      std::array<double, 3> pos{};
      if (encoding == Encoding::kAscii) next_value = values.size();  // one record per line
      for (int k = 0; k < static_cast<int>(el.properties.size()); ++k) {
        const PlyProperty& p = el.properties[k];
        if (!p.is_list) {
          double v;
          if (!read_value(p.type, &v))
            return ParseError(where() + "file ends or is malformed inside element '" + el.name +
                              "' record " + std::to_string(r));
          if (k == ix) pos[0] = v;
          if (k == iy) pos[1] = v;
          if (k == iz) pos[2] = v;
          continue;
        }
        double count;
        if (!read_value(p.count_type, &count) || count < 0 || count != std::floor(count))
          return ParseError(where() + "bad list length in element '" + el.name + "' record " +
                            std::to_string(r));
        for (long long c = 0; c < static_cast<long long>(count); ++c) {
          double v;
          if (!read_value(p.type, &v))
            return ParseError(where() + "file ends or is malformed inside element '" + el.name +
                              "' record " + std::to_string(r));
          if (k == iface) {
            if (v != std::floor(v))
              return ParseError(where() + "non-integer face index in face " + std::to_string(r));
            raw.face_corners.push_back(static_cast<long long>(v));
          }
        }
      }
      if (is_vertex) raw.vertices.push_back(pos);
      if (is_face) {
        raw.face_offsets.push_back(static_cast<int>(raw.face_corners.size()));
        raw.face_lines.push_back(encoding == Encoding::kAscii ? value_line : 0);
      }
    }
  }
  if (!have_vertices) return ParseError(path + ": PLY file has no vertex element");
  return Finish(path, raw, opt, warnings);
}

// ------------------------------------------------------------------------------------ writing
void AppendDouble(std::string* out, double v) { out->append(FormatNumber(v)); }

void AppendInt(std::string* out, long long v) {
  char buf[24];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);
  out->append(buf, r.ptr);
}

template <typename T>
void AppendBinary(std::string* out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out->append(b, sizeof(T));
}

bool HostIsLittleEndian() {
  const uint16_t one = 1;
  unsigned char b;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

void AppendVertexLines(std::string* out, const Mesh& m, const char* prefix) {
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    out->append(prefix);
    for (int c = 0; c < 3; ++c) {
      if (c) out->push_back(' ');
      AppendDouble(out, m.V(i, c));
    }
    out->push_back('\n');
  }
}

void AppendFaceLines(std::string* out, const Mesh& m, const char* prefix, int base) {
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    out->append(prefix);
    for (int c = 0; c < 3; ++c) {
      if (c) out->push_back(' ');
      AppendInt(out, m.F(f, c) + base);
    }
    out->push_back('\n');
  }
}

}  // namespace

Result<MeshFormat> MeshFormatFromPath(const std::string& path) {
  const std::string ext = Lower(std::filesystem::path(path).extension().string());
  if (ext == ".obj") return MeshFormat::kObj;
  if (ext == ".ply") return MeshFormat::kPly;
  if (ext == ".off") return MeshFormat::kOff;
  return InvalidArgument(path + ": unknown mesh extension '" + ext +
                         "' (glass reads .obj, .ply, .off)");
}

bool HasMeshExtension(const std::string& path) { return MeshFormatFromPath(path).ok(); }

Status ValidateMesh(const Mesh& mesh, const std::string& name, std::vector<std::string>* warnings) {
  const Eigen::Index nv = mesh.V.rows();
  for (Eigen::Index i = 0; i < nv; ++i)
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(mesh.V(i, c)))
        return InvalidArgument(name + ": vertex " + std::to_string(i) + " has a non-finite (" +
                               (std::isnan(mesh.V(i, c)) ? "NaN" : "Inf") + ") coordinate");
  int degenerate = 0;
  std::string first;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    for (int c = 0; c < 3; ++c)
      if (mesh.F(f, c) < 0 || mesh.F(f, c) >= nv)
        return InvalidArgument(name + ": face " + std::to_string(f) + " index " +
                               std::to_string(mesh.F(f, c)) + " out of range [0, " +
                               std::to_string(nv) + ")");
    const int a = mesh.F(f, 0), b = mesh.F(f, 1), c = mesh.F(f, 2);
    const bool repeated = a == b || b == c || a == c;
    const Eigen::Vector3d e1 = (mesh.V.row(b) - mesh.V.row(a)).transpose();
    const Eigen::Vector3d e2 = (mesh.V.row(c) - mesh.V.row(a)).transpose();
    if (repeated || e1.cross(e2).norm() == 0.0) {
      if (degenerate++ == 0) first = std::to_string(f);
    }
  }
  if (degenerate > 0 && warnings)
    warnings->push_back(name + ": " + std::to_string(degenerate) +
                        " degenerate face(s) (repeated corner or zero area), first is face " +
                        first);
  return Status::Ok();
}

Result<Mesh> ReadMesh(const std::string& path, const ReadMeshOptions& options,
                      std::vector<std::string>* warnings) {
  Result<MeshFormat> format = MeshFormatFromPath(path);
  if (!format.ok()) return format.status();
  Result<std::string> text = ReadFileToString(path);
  if (!text.ok()) return text.status();
  if (text->empty()) return ParseError(path + ": file is empty");
  switch (*format) {
    case MeshFormat::kObj:
      return ReadObj(path, *text, options, warnings);
    case MeshFormat::kOff:
      return ReadOff(path, *text, options, warnings);
    case MeshFormat::kPly:
      return ReadPly(path, *text, options, warnings);
  }
  return InvalidArgument(path + ": unhandled format");
}

Status WriteMesh(const std::string& path, const Mesh& mesh, const WriteMeshOptions& options) {
  Result<MeshFormat> format = MeshFormatFromPath(path);
  if (!format.ok()) return format.status();
  GLASS_RETURN_IF_ERROR(ValidateMesh(mesh, path));
  std::string out;
  out.reserve(static_cast<size_t>(mesh.V.rows()) * 64 + static_cast<size_t>(mesh.F.rows()) * 24);
  switch (*format) {
    case MeshFormat::kObj:
      out += "# written by glass\n";
      AppendVertexLines(&out, mesh, "v ");
      AppendFaceLines(&out, mesh, "f ", 1);
      break;
    case MeshFormat::kOff:
      out += "OFF\n";
      AppendInt(&out, mesh.V.rows());
      out += ' ';
      AppendInt(&out, mesh.F.rows());
      out += " 0\n";
      AppendVertexLines(&out, mesh, "");
      AppendFaceLines(&out, mesh, "3 ", 0);
      break;
    case MeshFormat::kPly: {
      const bool binary = options.binary;
      out += "ply\nformat ";
      out +=
          binary ? (HostIsLittleEndian() ? "binary_little_endian" : "binary_big_endian") : "ascii";
      out += " 1.0\ncomment written by glass\nelement vertex ";
      AppendInt(&out, mesh.V.rows());
      out += "\nproperty double x\nproperty double y\nproperty double z\nelement face ";
      AppendInt(&out, mesh.F.rows());
      out += "\nproperty list uchar int vertex_indices\nend_header\n";
      if (!binary) {
        AppendVertexLines(&out, mesh, "");
        AppendFaceLines(&out, mesh, "3 ", 0);
      } else {
        for (Eigen::Index i = 0; i < mesh.V.rows(); ++i)
          for (int c = 0; c < 3; ++c) AppendBinary<double>(&out, mesh.V(i, c));
        for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
          AppendBinary<uint8_t>(&out, 3);
          for (int c = 0; c < 3; ++c) AppendBinary<int32_t>(&out, mesh.F(f, c));
        }
      }
      break;
    }
  }
  return WriteFileAtomic(path, out);
}

}  // namespace glass
