#include "augment/run_folder.h"

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>

#include "common/format.h"
#include "io/atomic_file.h"
#include "io/config.h"
#include "io/text_arrays.h"

namespace glass {

namespace {

// Field-by-field reader of one CSV line; the first error sticks and names the column.
class Fields {
 public:
  Fields(const std::string& line, const std::string& where, const std::vector<std::string>& names)
      : f_(SplitCsvLine(line)), where_(where), names_(names) {}
  bool Count(size_t n) {
    if (f_.size() != n && status_.ok())
      status_ = ParseError(where_ + ": " + std::to_string(f_.size()) + " fields, expected " +
                           std::to_string(n));
    return status_.ok();
  }
  int Int(size_t i) {
    int v = 0;
    const std::string& s = f_[i];
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (r.ec != std::errc() || r.ptr != s.data() + s.size() || s.empty()) Bad(i, "an integer");
    return v;
  }
  double Double(size_t i) {
    double v = 0;
    if (!ParseNumber(f_[i], &v)) Bad(i, "a number");
    return v;
  }
  ShapeOutcome Outcome(size_t i) {
    ShapeOutcome o = ShapeOutcome::kFailed;
    std::string valid;
    if (f_[i] == "already feasible") return ShapeOutcome::kAlreadyFeasible;
    if (!FindEnum(f_[i], ShapeOutcomeNames(), &o, &valid)) Bad(i, "one of " + valid);
    return o;
  }
  const std::string& Text(size_t i) const { return f_[i]; }
  bool Blank(size_t i) const { return f_[i].empty(); }
  const Status& status() const { return status_; }

 private:
  void Bad(size_t i, const std::string& what) {
    if (!status_.ok()) return;
    const std::string col = i < names_.size() ? names_[i] : "column " + std::to_string(i + 1);
    status_ = ParseError(where_ + ": " + col + " = '" + f_[i] + "' is not " + what);
  }
  std::vector<std::string> f_;
  std::string where_;
  const std::vector<std::string>& names_;
  Status status_;
};

std::string Join(const Eigen::VectorXd& v) {
  std::string s;
  for (Eigen::Index i = 0; i < v.size(); ++i) s += "," + FormatNumber(v(i));
  return s;
}

const std::vector<std::string>& AttemptColumns() {
  static const std::vector<std::string> c = SplitCsvLine(AttemptsHeader());
  return c;
}

// Complete lines of a text file. A trailing line without '\n' (cut by a kill) is dropped from
// the file too, so that appending continues on a line boundary.
Result<std::vector<std::string>> ReadLines(const std::string& path) {
  Result<std::string> text = ReadFileToString(path);
  if (!text.ok()) return text.status();
  std::vector<std::string> lines;
  size_t start = 0;
  for (size_t end; (end = text->find('\n', start)) != std::string::npos; start = end + 1)
    lines.push_back(text->substr(start, end - start));
  if (start < text->size()) {
    std::string whole;
    for (const std::string& l : lines) whole += l + "\n";
    GLASS_RETURN_IF_ERROR(WriteFileAtomic(path, whole));
  }
  return lines;
}

struct StateFields {
  RunState& s;
  template <class V>
  void VisitFields(V& v) {
    v.Enum("phase", s.phase, RunPhaseNames(), "");
    v.Field("round", s.round, "");
    v.Field("round_start", s.round_start, "");
    v.Field("reached_target", s.reached_target, "");
  }
};

}  // namespace

const FolderKind& AugmentRunKind() {
  static const FolderKind kind{
      "glass augment run 1",
      "a glass augment run",
      {R"(config\.json|state\.json|landmarks\.txt|manifest\.csv|attempts\.csv|log\.txt)",
       R"(model\.vae|codes\.csv|map\.txt)", R"(shapes/\d{6,}\.obj)",
       R"(checkpoints/round_\d{2,}\.vae)", R"((landmarks|shapes)-highres/\d{6,}\.obj)"},
      {R"(shapes|checkpoints|landmarks-highres|shapes-highres)"}};
  return kind;
}

const EnumNames<RunPhase>& RunPhaseNames() {
  static const EnumNames<RunPhase> n = {{"train", RunPhase::kTrain},
                                        {"explore", RunPhase::kExplore},
                                        {"final", RunPhase::kFinal},
                                        {"done", RunPhase::kDone}};
  return n;
}

const EnumNames<ShapeOutcome>& ShapeOutcomeNames() {
  static const EnumNames<ShapeOutcome> n = {
      {"landmark", ShapeOutcome::kLandmark},   {"unprojected", ShapeOutcome::kUnprojected},
      {"projected", ShapeOutcome::kProjected}, {"already_feasible", ShapeOutcome::kAlreadyFeasible},
      {"rejected", ShapeOutcome::kRejected},   {"failed", ShapeOutcome::kFailed}};
  return n;
}

ShapeOutcome OutcomeOf(const SeedResult& r) {
  if (!r.projected) return ShapeOutcome::kUnprojected;
  switch (r.outcome) {
    case ProjectionOutcome::kProjected:
      return ShapeOutcome::kProjected;
    case ProjectionOutcome::kAlreadyFeasible:
      return ShapeOutcome::kAlreadyFeasible;
    case ProjectionOutcome::kRejected:
      return ShapeOutcome::kRejected;
    case ProjectionOutcome::kFailed:
      return ShapeOutcome::kFailed;
  }
  return ShapeOutcome::kFailed;
}

std::string ManifestHeader(int k, int K) {
  std::string h =
      "id,file,parent,root,round,outcome,energy_before,energy_after,alpha,predicted_energy";
  for (int i = 0; i < k; ++i) h += ",lambda_" + std::to_string(i);
  for (int i = 0; i < K; ++i) h += ",z_" + std::to_string(i);
  return h;
}

std::string FormatManifestRow(const ManifestRow& r, int k) {
  std::string s = std::to_string(r.id) + "," + r.file + "," + std::to_string(r.parent) + "," +
                  std::to_string(r.root) + "," + std::to_string(r.round) + "," +
                  EnumName(r.outcome, ShapeOutcomeNames()) + "," + FormatNumber(r.energy_before) +
                  "," + FormatNumber(r.energy_after) + "," + FormatNumber(r.alpha) + "," +
                  FormatNumber(r.predicted_energy);
  s += r.eigenvalues.size() == 0 ? std::string(k, ',') : Join(r.eigenvalues);
  return s + Join(r.code);
}

Result<ManifestRow> ParseManifestRow(const std::string& line, int k, int K,
                                     const std::string& where) {
  const std::vector<std::string> names = SplitCsvLine(ManifestHeader(k, K));
  Fields f(line, where, names);
  if (!f.Count(10 + static_cast<size_t>(k) + K)) return f.status();
  ManifestRow r;
  r.id = f.Int(0);
  r.file = f.Text(1);
  r.parent = f.Int(2);
  r.root = f.Int(3);
  r.round = f.Int(4);
  r.outcome = f.Outcome(5);
  r.energy_before = f.Double(6);
  r.energy_after = f.Double(7);
  r.alpha = f.Double(8);
  r.predicted_energy = f.Double(9);
  bool blank = k > 0;
  for (int i = 0; i < k; ++i) blank = blank && f.Blank(10 + i);
  if (!blank) {
    r.eigenvalues.resize(k);
    for (int i = 0; i < k; ++i) r.eigenvalues(i) = f.Double(10 + i);
  }
  r.code.resize(K);
  for (int i = 0; i < K; ++i) r.code(i) = f.Double(10 + k + i);
  if (!f.status().ok()) return f.status();
  if (r.id < 0 || r.root < 0 || r.round < 0 || r.parent < -1 || r.parent >= r.id || r.root > r.id)
    return ParseError(where + ": ids out of order (id " + std::to_string(r.id) + ", parent " +
                      std::to_string(r.parent) + ", root " + std::to_string(r.root) + ")");
  return r;
}

AttemptRow AttemptRowOf(const SeedResult& r, int round, int seed, int id) {
  AttemptRow a;
  a.round = round;
  a.seed = seed;
  a.id = id;
  a.outcome = OutcomeOf(r);
  a.energy_before = r.energy_before;
  a.energy_after = r.energy_after;
  a.alpha = r.alpha;
  a.predicted_energy = r.predicted_energy;
  a.winner = r.winner;
  a.halvings = r.halvings;
  a.timings = r.timings;
  return a;
}

ManifestRow ManifestRowOf(const SeedResult& r, int round, int seed, int id, int root) {
  ManifestRow m;
  m.id = id;
  m.file = RunFolder::ShapeFile(id);
  m.parent = seed;
  m.root = root;
  m.round = round;
  m.outcome = OutcomeOf(r);
  m.energy_before = r.energy_before;
  m.energy_after = r.energy_after;
  m.alpha = r.alpha;
  m.predicted_energy = r.predicted_energy;
  m.eigenvalues = r.eigenvalues;
  m.code = r.code;
  return m;
}

std::string AttemptsHeader() {
  return "round,seed,id,outcome,energy_before,energy_after,alpha,predicted_energy,winner,"
         "halvings,seconds_encode,seconds_hessian,seconds_eigen,seconds_decode,seconds_mmr,"
         "seconds_projection";
}

std::string FormatAttemptRow(const AttemptRow& r) {
  std::string s = std::to_string(r.round) + "," + std::to_string(r.seed) + "," +
                  std::to_string(r.id) + "," + EnumName(r.outcome, ShapeOutcomeNames()) + "," +
                  FormatNumber(r.energy_before) + "," + FormatNumber(r.energy_after) + "," +
                  FormatNumber(r.alpha) + "," + FormatNumber(r.predicted_energy) + "," +
                  std::to_string(r.winner) + "," + std::to_string(r.halvings);
  const SeedTimings& t = r.timings;
  for (double x : {t.encode, t.hessian, t.eigen, t.decode, t.mmr, t.projection})
    s += "," + FormatNumber(x);
  return s;
}

Result<AttemptRow> ParseAttemptRow(const std::string& line, const std::string& where) {
  Fields f(line, where, AttemptColumns());
  if (!f.Count(AttemptColumns().size())) return f.status();
  AttemptRow r;
  r.round = f.Int(0);
  r.seed = f.Int(1);
  r.id = f.Int(2);
  r.outcome = f.Outcome(3);
  r.energy_before = f.Double(4);
  r.energy_after = f.Double(5);
  r.alpha = f.Double(6);
  r.predicted_energy = f.Double(7);
  r.winner = f.Int(8);
  r.halvings = f.Int(9);
  SeedTimings& t = r.timings;
  double* slots[] = {&t.encode, &t.hessian, &t.eigen, &t.decode, &t.mmr, &t.projection};
  for (int i = 0; i < 6; ++i) *slots[i] = f.Double(10 + i);
  if (!f.status().ok()) return f.status();
  if (r.round < 1 || r.seed < 0 || r.id < -1)
    return ParseError(where + ": round, seed or id out of range");
  return r;
}

// ------------------------------------------------------------------------------------ RunFolder

Status RunFolder::Create(const std::string& out, bool force,
                         const std::function<Status(const RunFolder& staging)>& fill) {
  return CreateOwnedFolder(out, AugmentRunKind(), force, [&](const std::string& dir) {
    const RunFolder staging(dir);
    GLASS_RETURN_IF_ERROR(staging.WriteState(RunState{}));
    return fill(staging);
  });
}

std::string RunFolder::ShapeFile(int id) { return "shapes/" + PaddedId(id) + ".obj"; }

std::string RunFolder::loop_shape(int id) const {
  return loop_shapes() + "/" + PaddedId(id) + ".obj";
}

std::string RunFolder::checkpoint(int round) const {
  char buf[32];
  std::snprintf(buf, sizeof buf, "checkpoints/round_%02d.vae", round);
  return Path(buf);
}

std::string RunFolder::landmark_highres(int id) const {
  return landmarks_highres() + "/" + PaddedId(id) + ".obj";
}

std::string RunFolder::shape_highres(int id) const {
  return shapes_highres() + "/" + PaddedId(id) + ".obj";
}

Result<RunState> RunFolder::ReadState() const {
  Result<ConfigNode> node = ConfigNode::ReadFile(state());
  if (!node.ok()) return node.status();
  RunState s;
  StateFields fields{s};
  GLASS_RETURN_IF_ERROR(ReadConfig(*node, &fields));
  GLASS_RETURN_IF_ERROR(node->CheckAllRead());
  if (s.round < 0 || s.round_start < 0)
    return ParseError(state() + ": round and round_start must be >= 0");
  return s;
}

Status RunFolder::WriteState(const RunState& s) const {
  RunState copy = s;
  StateFields fields{copy};
  ConfigNode node;
  WriteConfig(fields, &node);
  return WriteFileAtomic(state(), node.Dump() + "\n");
}

Result<std::vector<std::string>> RunFolder::ReadLandmarkSources() const {
  Result<std::vector<std::string>> lines = ReadLines(landmarks());
  if (!lines.ok()) return lines.status();
  std::vector<std::string> files;
  for (size_t i = 0; i < lines->size(); ++i) {
    const std::string& l = (*lines)[i];
    if (l.empty() || l[0] == '#') continue;
    const size_t space = l.find(' ');
    const std::string id = l.substr(0, space);
    if (space == std::string::npos || id != std::to_string(files.size()))
      return ParseError(landmarks() + ": line " + std::to_string(i + 1) + " is not '" +
                        std::to_string(files.size()) + " FILE'");
    files.push_back(l.substr(space + 1));
  }
  return files;
}

Result<std::vector<ManifestRow>> RunFolder::ReadManifest(int k, int K) const {
  Result<std::vector<std::string>> lines = ReadLines(manifest());
  if (!lines.ok()) return lines.status();
  if (lines->empty() || (*lines)[0] != ManifestHeader(k, K))
    return ParseError(manifest() + ": missing or foreign header (expected " + std::to_string(k) +
                      " eigenvalue and " + std::to_string(K) + " code columns)");
  std::vector<ManifestRow> rows;
  for (size_t i = 1; i < lines->size(); ++i) {
    const std::string where = manifest() + ": line " + std::to_string(i + 1);
    Result<ManifestRow> r = ParseManifestRow((*lines)[i], k, K, where);
    if (!r.ok()) return r.status();
    if (r->id != static_cast<int>(rows.size()) || r->file != ShapeFile(r->id))
      return ParseError(where + " is not shape " + std::to_string(rows.size()) + " (" +
                        ShapeFile(static_cast<int>(rows.size())) + ")");
    rows.push_back(std::move(*r));
  }
  return rows;
}

Result<std::vector<AttemptRow>> RunFolder::ReadAttempts() const {
  Result<std::vector<std::string>> lines = ReadLines(attempts());
  if (!lines.ok()) return lines.status();
  if (lines->empty() || (*lines)[0] != AttemptsHeader())
    return ParseError(attempts() + ": missing or foreign header");
  std::vector<AttemptRow> rows;
  for (size_t i = 1; i < lines->size(); ++i) {
    Result<AttemptRow> r =
        ParseAttemptRow((*lines)[i], attempts() + ": line " + std::to_string(i + 1));
    if (!r.ok()) return r.status();
    rows.push_back(*r);
  }
  return rows;
}

Status RunFolder::WriteManifest(const std::vector<ManifestRow>& rows, int k, int K) const {
  std::string text = ManifestHeader(k, K) + "\n";
  for (const ManifestRow& r : rows) text += FormatManifestRow(r, k) + "\n";
  return WriteFileAtomic(manifest(), text);
}

Status RunFolder::WriteAttempts(const std::vector<AttemptRow>& rows) const {
  std::string text = AttemptsHeader() + "\n";
  for (const AttemptRow& r : rows) text += FormatAttemptRow(r) + "\n";
  return WriteFileAtomic(attempts(), text);
}

// ---------------------------------------------------------------------------------- RunAppender

RunAppender::~RunAppender() {
  if (f_) std::fclose(f_);
}

Status RunAppender::Open(const std::string& path) {
  if (f_) std::fclose(f_);
  path_ = path;
  f_ = std::fopen(path.c_str(), "a");
  return f_ ? Status::Ok()
            : IoError(path + ": cannot open for appending (" + std::strerror(errno) + ")");
}

Status RunAppender::Append(const std::string& line) {
  if (!f_) return IoError(path_ + ": not open");
  if (std::fputs((line + "\n").c_str(), f_) < 0 || std::fflush(f_) != 0)
    return IoError(path_ + ": write failed (disk full?)");
  return Status::Ok();
}

}  // namespace glass
