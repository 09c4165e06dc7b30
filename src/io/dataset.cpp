#include "io/dataset.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <sstream>

#include "io/atomic_file.h"

namespace glass {

namespace fs = std::filesystem;

bool NaturalLess(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) &&
        std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      // Compare digit runs by value: strip leading zeros, then by length, then lexically.
      size_t ia = i, jb = j;
      while (ia + 1 < i2 && a[ia] == '0') ++ia;
      while (jb + 1 < j2 && b[jb] == '0') ++jb;
      if (i2 - ia != j2 - jb) return i2 - ia < j2 - jb;
      const int c = a.compare(ia, i2 - ia, b, jb, j2 - jb);
      if (c != 0) return c < 0;
      if (i2 - i != j2 - j) return i2 - i < j2 - j;  // "01" after "1": fewer zeros first
      i = i2;
      j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

Status CheckSameTopology(const Mesh& mesh, const std::string& name, const MatrixX3i& reference_F,
                         Eigen::Index reference_num_vertices, const std::string& reference_name) {
  if (mesh.V.rows() != reference_num_vertices)
    return InvalidArgument(name + ": vertex count differs: " + std::to_string(mesh.V.rows()) +
                           " vertices, but " + reference_name + " has " +
                           std::to_string(reference_num_vertices));
  if (mesh.F.rows() != reference_F.rows())
    return InvalidArgument(name + ": face count differs: " + std::to_string(mesh.F.rows()) +
                           " faces, but " + reference_name + " has " +
                           std::to_string(reference_F.rows()));
  // A face may start at any of its corners (exporters differ): (a, b, c), (b, c, a) and (c, a, b)
  // are one oriented triangle, and the reference's face list stands for every mesh.
  auto rotation_of = [](const Eigen::RowVector3i& f, const Eigen::RowVector3i& r) {
    for (int k = 0; k < 3; ++k)
      if (f(k) == r(0) && f((k + 1) % 3) == r(1) && f((k + 2) % 3) == r(2)) return true;
    return false;
  };
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::RowVector3i face = mesh.F.row(f), ref = reference_F.row(f);
    if (rotation_of(face, ref)) continue;
    const bool reversed = rotation_of(Eigen::RowVector3i(face(0), face(2), face(1)), ref);
    return InvalidArgument(name + ": face list differs from " + reference_name + " at face " +
                           std::to_string(f) +
                           (reversed ? " (the same corners in the opposite order: a flipped face)"
                                     : " (not the same triangulation)"));
  }
  return Status::Ok();
}

Result<Dataset> LoadDatasetFiles(const std::vector<std::string>& files,
                                 const DatasetOptions& options) {
  if (files.empty()) return InvalidArgument("dataset: no mesh files given");
  Dataset ds;
  ReadMeshOptions read_options;
  read_options.triangulate = options.triangulate;
  for (const std::string& file : files) {
    Result<Mesh> mesh = ReadMesh(file, read_options, &ds.warnings);
    if (!mesh.ok()) return mesh.status();
    if (ds.poses.empty()) {
      ds.F = mesh->F;
    } else {
      GLASS_RETURN_IF_ERROR(CheckSameTopology(*mesh, file, ds.F, ds.poses[0].rows(), ds.files[0]));
    }
    ds.files.push_back(file);
    ds.poses.push_back(std::move(mesh->V));
  }
  return ds;
}

Result<Dataset> LoadDataset(const std::string& path, const DatasetOptions& options) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return IoError(path + ": dataset path does not exist");
  std::vector<std::string> files;
  std::vector<std::string> ignored;
  if (fs::is_directory(path, ec)) {
    for (const auto& entry : fs::directory_iterator(path, ec)) {
      std::error_code st_ec;
      // A link whose target is gone is bad input, not a file to skip in silence.
      if (entry.is_symlink(st_ec) && !fs::exists(entry.status(st_ec)))
        return IoError(entry.path().string() + ": dangling symbolic link in the dataset folder");
      if (!entry.is_regular_file(st_ec)) continue;
      const std::string p = entry.path().string();
      if (HasMeshExtension(p)) {
        files.push_back(p);
      } else if (options.strict_extensions) {
        return InvalidArgument(p + ": unknown mesh extension '" +
                               entry.path().extension().string() +
                               "' in dataset folder (glass reads .obj, .ply, .off)");
      } else {
        ignored.push_back(entry.path().filename().string());
      }
    }
    if (ec) return IoError(path + ": cannot list folder (" + ec.message() + ")");
    if (files.empty())
      return InvalidArgument(path + ": dataset folder holds no mesh files (.obj, .ply, .off)");
    std::sort(files.begin(), files.end(), NaturalLess);
  } else if (HasMeshExtension(path)) {
    files.push_back(path);  // one mesh, not a list of them
  } else {
    Result<std::string> text = ReadFileToString(path);
    if (!text.ok()) return text.status();
    std::istringstream in(*text);
    std::string line;
    const fs::path base = fs::path(path).parent_path();
    while (std::getline(in, line)) {
      const size_t hash = line.find('#');
      if (hash != std::string::npos) line.resize(hash);
      const size_t b = line.find_first_not_of(" \t\r");
      if (b == std::string::npos) continue;
      line = line.substr(b, line.find_last_not_of(" \t\r") - b + 1);
      fs::path p(line);
      files.push_back((p.is_absolute() ? p : base / p).string());
    }
    if (files.empty()) return InvalidArgument(path + ": dataset list names no files");
  }
  Result<Dataset> ds = LoadDatasetFiles(files, options);
  if (ds.ok() && !ignored.empty()) {
    std::sort(ignored.begin(), ignored.end(), NaturalLess);
    std::string list;
    for (const auto& n : ignored) list += (list.empty() ? "" : ", ") + n;
    ds->warnings.push_back(path + ": ignored " + std::to_string(ignored.size()) +
                           " non-mesh file(s): " + list);
  }
  return ds;
}

}  // namespace glass
