#include "io/npz.h"

#include <array>
#include <cstring>
#include <limits>
#include <map>

#include "io/atomic_file.h"

namespace glass {

namespace {

uint32_t Crc32(const std::string& data) {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  uint32_t c = 0xFFFFFFFFu;
  for (unsigned char b : data) c = table[(c ^ b) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

template <typename T>
void Put(std::string* out, T v) {  // little-endian (x86-64 and every numpy default)
  char bytes[sizeof(T)];
  std::memcpy(bytes, &v, sizeof(T));
  out->append(bytes, sizeof(T));
}

template <typename T>
T Get(const std::string& in, size_t at) {
  T v;
  std::memcpy(&v, in.data() + at, sizeof(T));
  return v;
}

// A .npy 1.0 file: magic, header dict padded so the data starts 64-byte aligned, raw data.
std::string Npy(const std::string& descr, const std::vector<int64_t>& shape,
                const std::string& data) {
  std::string dims;
  for (size_t k = 0; k < shape.size(); ++k) dims += (k ? ", " : "") + std::to_string(shape[k]);
  if (shape.size() == 1) dims += ",";  // numpy's one-element tuple "(N,)"
  std::string header = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': (" + dims + "), }";
  const size_t unpadded = 10 + header.size() + 1;
  header += std::string((64 - unpadded % 64) % 64, ' ') + "\n";
  std::string out = "\x93NUMPY";
  out += '\x01';
  out += '\x00';
  Put<uint16_t>(&out, static_cast<uint16_t>(header.size()));
  return out + header + data;
}

struct Entry {
  std::string name, data;
};

std::string Zip(const std::vector<Entry>& entries) {
  std::string out, central;
  for (const Entry& e : entries) {
    const uint32_t crc = Crc32(e.data), size = static_cast<uint32_t>(e.data.size()),
                   offset = static_cast<uint32_t>(out.size());
    auto common = [&](std::string* s) {
      Put<uint16_t>(s, 20);  // version needed: 2.0
      Put<uint16_t>(s, 0);   // flags
      Put<uint16_t>(s, 0);   // method: stored
      Put<uint16_t>(s, 0);   // time
      Put<uint16_t>(s, 0x21);  // date: 1980-01-01
      Put<uint32_t>(s, crc);
      Put<uint32_t>(s, size);
      Put<uint32_t>(s, size);
      Put<uint16_t>(s, static_cast<uint16_t>(e.name.size()));
      Put<uint16_t>(s, 0);  // extra field length
    };
    Put<uint32_t>(&out, 0x04034b50);
    common(&out);
    out += e.name + e.data;
    Put<uint32_t>(&central, 0x02014b50);
    Put<uint16_t>(&central, 20);  // version made by
    common(&central);
    Put<uint16_t>(&central, 0);  // comment length
    Put<uint16_t>(&central, 0);  // disk
    Put<uint16_t>(&central, 0);  // internal attributes
    Put<uint32_t>(&central, 0);  // external attributes
    Put<uint32_t>(&central, offset);
    central += e.name;
  }
  const uint32_t central_offset = static_cast<uint32_t>(out.size());
  out += central;
  Put<uint32_t>(&out, 0x06054b50);
  Put<uint16_t>(&out, 0);
  Put<uint16_t>(&out, 0);
  Put<uint16_t>(&out, static_cast<uint16_t>(entries.size()));
  Put<uint16_t>(&out, static_cast<uint16_t>(entries.size()));
  Put<uint32_t>(&out, static_cast<uint32_t>(central.size()));
  Put<uint32_t>(&out, central_offset);
  Put<uint16_t>(&out, 0);
  return out;
}

// The .npy entries of an archive by name (stored entries only), read through the central
// directory.
Result<std::map<std::string, std::string>> Unzip(const std::string& zip, const std::string& path) {
  const Status bad = ParseError(path + ": not an uncompressed npz archive written by glass");
  if (zip.size() < 22 || Get<uint32_t>(zip, zip.size() - 22) != 0x06054b50) return bad;
  const size_t count = Get<uint16_t>(zip, zip.size() - 12);
  size_t at = Get<uint32_t>(zip, zip.size() - 6);
  std::map<std::string, std::string> files;
  for (size_t i = 0; i < count; ++i) {
    if (at + 46 > zip.size() || Get<uint32_t>(zip, at) != 0x02014b50) return bad;
    const uint16_t method = Get<uint16_t>(zip, at + 10);
    const uint32_t crc = Get<uint32_t>(zip, at + 16), size = Get<uint32_t>(zip, at + 20);
    const uint16_t name_len = Get<uint16_t>(zip, at + 28), extra = Get<uint16_t>(zip, at + 30),
                   comment = Get<uint16_t>(zip, at + 32);
    const uint32_t local = Get<uint32_t>(zip, at + 42);
    if (at + 46 + name_len > zip.size()) return bad;
    const std::string name = zip.substr(at + 46, name_len);
    if (method != 0) return ParseError(path + ": entry " + name + " is compressed");
    if (local + 30 > zip.size()) return bad;
    const size_t data = local + 30 + Get<uint16_t>(zip, local + 26) + Get<uint16_t>(zip, local + 28);
    if (data + size > zip.size()) return ParseError(path + ": entry " + name + " is truncated");
    files[name] = zip.substr(data, size);
    if (Crc32(files[name]) != crc) return ParseError(path + ": entry " + name + " fails its CRC");
    at += 46 + name_len + extra + comment;
  }
  return files;
}

// The data of a .npy written by Npy, checked against the expected dtype and element count.
Result<std::string> NpyData(const std::string& npy, const std::string& descr,
                            std::vector<int64_t>* shape, const std::string& where) {
  if (npy.size() < 10 || npy.compare(0, 6, "\x93NUMPY") != 0)
    return ParseError(where + ": not a .npy array");
  const size_t header_len = Get<uint16_t>(npy, 8);
  if (10 + header_len > npy.size()) return ParseError(where + ": truncated header");
  const std::string header = npy.substr(10, header_len);
  if (header.find("'descr': '" + descr + "'") == std::string::npos ||
      header.find("'fortran_order': False") == std::string::npos)
    return ParseError(where + ": expected C-order " + descr);
  const size_t open = header.find("'shape': ("), close = header.find(')', open);
  if (open == std::string::npos || close == std::string::npos)
    return ParseError(where + ": no shape");
  shape->clear();
  int64_t elements = 1;
  std::string dims = header.substr(open + 10, close - open - 10);
  for (size_t p = 0; p < dims.size();) {
    const size_t comma = dims.find(',', p);
    const std::string d = dims.substr(p, comma == std::string::npos ? std::string::npos : comma - p);
    if (d.find_first_not_of(' ') != std::string::npos) {
      try {
        shape->push_back(std::stoll(d));
      } catch (const std::exception&) {
        return ParseError(where + ": bad shape '" + dims + "'");
      }
      if (shape->back() < 0 || (shape->back() > 0 && elements > INT64_MAX / shape->back()))
        return ParseError(where + ": bad shape '" + dims + "'");
      elements *= shape->back();
    }
    if (comma == std::string::npos) break;
    p = comma + 1;
  }
  const size_t item = descr == "<i4" ? 4 : 8;
  if (static_cast<uint64_t>(elements) * item != npy.size() - 10 - header_len)
    return ParseError(where + ": data size does not match shape (" + dims + ")");
  return npy.substr(10 + header_len);
}

}  // namespace

ShapeArrays NumberedShapes(std::vector<MatrixX3d> shapes, const MatrixX3i& F) {
  ShapeArrays a{std::move(shapes), F, {}};
  for (size_t i = 0; i < a.shapes.size(); ++i) a.ids.push_back(static_cast<int64_t>(i));
  return a;
}

Status WriteShapesNpz(const std::string& path, const ShapeArrays& a) {
  const size_t n = a.shapes.size();
  if (a.ids.size() != n)
    return InvalidArgument(path + ": " + std::to_string(a.ids.size()) + " ids for " +
                           std::to_string(n) + " shapes");
  const int64_t V = n ? a.shapes[0].rows() : 0;
  for (size_t i = 0; i < n; ++i)
    if (a.shapes[i].rows() != V)
      return InvalidArgument(path + ": shape " + std::to_string(i) + " has " +
                             std::to_string(a.shapes[i].rows()) + " vertices, shape 0 " +
                             std::to_string(V));
  const double bytes = 24.0 * static_cast<double>(n) * static_cast<double>(V) +
                       12.0 * static_cast<double>(a.F.rows()) + 8.0 * n + 4096;
  if (bytes >= static_cast<double>(std::numeric_limits<uint32_t>::max()))
    return InvalidArgument(path + ": " + std::to_string(n) + " shapes of " + std::to_string(V) +
                           " vertices exceed the npz format's 4 GiB here (no zip64); use the mesh "
                           "files");
  std::string shapes;
  shapes.reserve(static_cast<size_t>(24 * n * V));
  for (const MatrixX3d& X : a.shapes)
    for (int64_t v = 0; v < V; ++v)
      for (int c = 0; c < 3; ++c) Put<double>(&shapes, X(v, c));
  std::string faces;
  for (Eigen::Index f = 0; f < a.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) Put<int32_t>(&faces, a.F(f, c));
  std::string ids;
  for (int64_t id : a.ids) Put<int64_t>(&ids, id);
  return WriteFileAtomic(
      path, Zip({{"shapes.npy", Npy("<f8", {static_cast<int64_t>(n), V, 3}, shapes)},
                 {"faces.npy", Npy("<i4", {a.F.rows(), 3}, faces)},
                 {"ids.npy", Npy("<i8", {static_cast<int64_t>(n)}, ids)}}));
}

Result<ShapeArrays> ReadShapesNpz(const std::string& path) {
  Result<std::string> zip = ReadFileToString(path);
  if (!zip.ok()) return zip.status();
  Result<std::map<std::string, std::string>> files = Unzip(*zip, path);
  if (!files.ok()) return files.status();
  for (const char* name : {"shapes.npy", "faces.npy", "ids.npy"})
    if (!files->count(name)) return ParseError(path + ": no " + name);
  std::vector<int64_t> s_shape, f_shape, i_shape;
  Result<std::string> s = NpyData((*files)["shapes.npy"], "<f8", &s_shape, path + ": shapes.npy");
  if (!s.ok()) return s.status();
  Result<std::string> f = NpyData((*files)["faces.npy"], "<i4", &f_shape, path + ": faces.npy");
  if (!f.ok()) return f.status();
  Result<std::string> i = NpyData((*files)["ids.npy"], "<i8", &i_shape, path + ": ids.npy");
  if (!i.ok()) return i.status();
  if (s_shape.size() != 3 || s_shape[2] != 3 || f_shape.size() != 2 || f_shape[1] != 3 ||
      i_shape.size() != 1 || i_shape[0] != s_shape[0])
    return ParseError(path + ": array shapes are not N×V×3, F×3 and N");
  ShapeArrays a;
  const int64_t n = s_shape[0], V = s_shape[1];
  size_t at = 0;
  for (int64_t k = 0; k < n; ++k) {
    MatrixX3d X(V, 3);
    for (int64_t v = 0; v < V; ++v)
      for (int c = 0; c < 3; ++c, at += 8) X(v, c) = Get<double>(*s, at);
    a.shapes.push_back(std::move(X));
  }
  a.F.resize(f_shape[0], 3);
  for (int64_t r = 0; r < f_shape[0]; ++r)
    for (int c = 0; c < 3; ++c) a.F(r, c) = Get<int32_t>(*f, 4 * (3 * r + c));
  for (int64_t k = 0; k < n; ++k) a.ids.push_back(Get<int64_t>(*i, 8 * k));
  return a;
}

}  // namespace glass
