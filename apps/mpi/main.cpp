// rigidsweep-mpi: the CAD sweep of an assembly across MPI ranks (docs/MPI.md).
//
//   mpirun -np N rigidsweep-mpi sweep assembly.step -o out.msh --gather [--size H] [--layers L]
//          [--report r.json]
//
// Every rank imports the file (meshing needs Gmsh's OCC model) and classifies it; rank 0's
// classification and groups decide (the others check that theirs agree). Groups of touching
// volumes go to ranks by greedy longest-processing-time on their cost; each rank sweeps its
// groups, each in a fresh pass. With --gather the results go to rank 0, which concatenates them in
// group order (so any N gives the same file) and writes one ordinary file; without it every rank
// writes its own piece (the gathered mesh's part, global ids from the groups' sizes) and rank 0
// merges only the pieces' reports, in a two-phase write across ranks. A failure on any rank
// is agreed on by all (Allreduce) after every phase: rank 0 prints the message of the first
// failing group and every rank exits with its code; nothing is written.
#include <fmt/format.h>
#include <mpi.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <climits>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <new>
#include <nlohmann/json.hpp>
#include <optional>
#include <rigidsweep/config/sweep_spec.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/atomic_file.hpp>
#include <rigidsweep/io/mesh_io.hpp>
#include <rigidsweep/io/partitioned.hpp>
#include <rigidsweep/quality/hex_quality.hpp>
#include <rigidsweep/sweep/cad_groups.hpp>
#include <rigidsweep/sweep/cad_session.hpp>
#include <string>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "../cad_cli.hpp"
#include "../cli_common.hpp"
#include "part.hpp"
#include "quality_merge.hpp"
#include "serialize.hpp"

namespace rigidsweep::mpi {
namespace {

namespace fs = std::filesystem;
using cli::CliError;
using util::Stopwatch;

constexpr const char* kName = "rigidsweep-mpi";

struct Failure {
  int code = 4;
  std::string message;
};

int exit_code_of(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::invalid_input:
      return 1;
    case ErrorKind::no_valid_result:
      return 2;
    case ErrorKind::io:
      return 3;
    case ErrorKind::internal:
      break;
  }
  return 4;
}

/// Runs f; an exception becomes a Failure with the code `rigidsweep` would exit with
/// (docs/EXIT_CODES.md).
template <class F>
std::optional<Failure> attempt(F&& f) {
  try {
    f();
    return std::nullopt;
  } catch (const CliError& e) {
    return Failure{1, e.what()};
  } catch (const Error& e) {
    return Failure{exit_code_of(e.kind()), e.what()};
  } catch (const fs::filesystem_error& e) {
    return Failure{3, e.what()};
  } catch (const std::bad_alloc&) {
    return Failure{4, "out of memory"};
  } catch (const std::exception& e) {
    return Failure{4, e.what()};
  }
}

class Comm {
public:
  Comm() {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  int rank() const { return rank_; }
  int size() const { return size_; }
  bool root() const { return rank_ == 0; }

  /// Collective: every rank passes its failure (or none) and the failure's key (its place in the
  /// run: a group index, or 0). \returns the failure with the smallest key (then the lowest rank),
  /// the same on every rank; nullopt when no rank failed.
  std::optional<Failure> agree(const std::optional<Failure>& mine, long long key = 0) const {
    long long k = mine ? key : LLONG_MAX, least = LLONG_MAX;
    MPI_Allreduce(&k, &least, 1, MPI_LONG_LONG, MPI_MIN, MPI_COMM_WORLD);
    if (least == LLONG_MAX) return std::nullopt;
    int r = mine && key == least ? rank_ : INT_MAX, owner = INT_MAX;
    MPI_Allreduce(&r, &owner, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    Failure f = mine && owner == rank_ ? *mine : Failure{};
    std::string text = f.message;
    broadcast(text, owner);
    MPI_Bcast(&f.code, 1, MPI_INT, owner, MPI_COMM_WORLD);
    f.message = text;
    return f;
  }

  void broadcast(std::string& s, int from) const {
    std::uint64_t n = s.size();
    MPI_Bcast(&n, 1, MPI_UINT64_T, from, MPI_COMM_WORLD);
    s.resize(n);
    send_chunks_bcast(s.data(), n, from);
  }

  /// Rank 0 receives every other rank's bytes, in rank order (chunks of at most 1 GiB, so any
  /// size passes MPI's int counts). \returns, on rank 0, one buffer per rank (its own included).
  std::vector<Bytes> gather(Bytes mine) const {
    constexpr std::uint64_t chunk = 1ull << 30;
    std::vector<Bytes> all;
    if (!root()) {
      std::uint64_t n = mine.size();
      MPI_Send(&n, 1, MPI_UINT64_T, 0, 1, MPI_COMM_WORLD);
      for (std::uint64_t at = 0; at < n; at += chunk)
        MPI_Send(mine.data() + at, static_cast<int>(std::min(chunk, n - at)), MPI_BYTE, 0, 2, MPI_COMM_WORLD);
      return all;
    }
    all.resize(static_cast<std::size_t>(size_));
    all[0] = std::move(mine);
    for (int r = 1; r < size_; ++r) {
      std::uint64_t n = 0;
      MPI_Recv(&n, 1, MPI_UINT64_T, r, 1, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      Bytes& b = all[static_cast<std::size_t>(r)];
      b.resize(n);
      for (std::uint64_t at = 0; at < n; at += chunk)
        MPI_Recv(b.data() + at, static_cast<int>(std::min(chunk, n - at)), MPI_BYTE, r, 2, MPI_COMM_WORLD,
                 MPI_STATUS_IGNORE);
    }
    return all;
  }

  /// Every rank sends out[r] to rank r (any size: chunks of at most 1 GiB). \returns, per rank,
  /// what it sent to this one (this rank's own out[rank] moved through).
  std::vector<Bytes> exchange(std::vector<Bytes> out) const {
    constexpr std::uint64_t chunk = 1ull << 30;
    const std::size_t n = static_cast<std::size_t>(size_);
    out.resize(n);
    std::vector<std::uint64_t> send_n(n), recv_n(n);
    for (std::size_t r = 0; r < n; ++r) send_n[r] = out[r].size();
    MPI_Alltoall(send_n.data(), 1, MPI_UINT64_T, recv_n.data(), 1, MPI_UINT64_T, MPI_COMM_WORLD);
    std::vector<Bytes> in(n);
    std::vector<MPI_Request> req;
    for (std::size_t r = 0; r < n; ++r) {
      if (static_cast<int>(r) == rank_) continue;
      in[r].resize(recv_n[r]);
      for (std::uint64_t at = 0; at < recv_n[r]; at += chunk)
        MPI_Irecv(in[r].data() + at, static_cast<int>(std::min(chunk, recv_n[r] - at)), MPI_BYTE,
                  static_cast<int>(r), 3, MPI_COMM_WORLD, &req.emplace_back());
    }
    for (std::size_t r = 0; r < n; ++r) {
      if (static_cast<int>(r) == rank_) continue;
      for (std::uint64_t at = 0; at < send_n[r]; at += chunk)
        MPI_Isend(out[r].data() + at, static_cast<int>(std::min(chunk, send_n[r] - at)), MPI_BYTE,
                  static_cast<int>(r), 3, MPI_COMM_WORLD, &req.emplace_back());
    }
    MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
    in[static_cast<std::size_t>(rank_)] = std::move(out[static_cast<std::size_t>(rank_)]);
    return in;
  }

  /// Every rank's bytes, on every rank (small ones: names).
  std::vector<Bytes> allgather(const Bytes& mine) const {
    int n = static_cast<int>(mine.size());
    std::vector<int> sizes(static_cast<std::size_t>(size_)), at(static_cast<std::size_t>(size_), 0);
    MPI_Allgather(&n, 1, MPI_INT, sizes.data(), 1, MPI_INT, MPI_COMM_WORLD);
    for (std::size_t r = 1; r < sizes.size(); ++r) at[r] = at[r - 1] + sizes[r - 1];
    Bytes flat(static_cast<std::size_t>(at.back() + sizes.back()));
    MPI_Allgatherv(mine.data(), n, MPI_BYTE, flat.data(), sizes.data(), at.data(), MPI_BYTE, MPI_COMM_WORLD);
    std::vector<Bytes> all;
    for (std::size_t r = 0; r < sizes.size(); ++r)
      all.emplace_back(flat.begin() + at[r], flat.begin() + at[r] + sizes[r]);
    return all;
  }

  /// Sums `v` element by element over every rank, in place.
  void sum(std::vector<long long>& v) const {
    MPI_Allreduce(MPI_IN_PLACE, v.data(), static_cast<int>(v.size()), MPI_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
  }

  double max(double x) const {
    double m = x;
    MPI_Allreduce(&x, &m, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    return m;
  }

  /// Every rank's values, on every rank (rank-major).
  std::vector<double> allgather(const std::vector<double>& mine) const {
    std::vector<double> all(mine.size() * static_cast<std::size_t>(size_));
    MPI_Allgather(mine.data(), static_cast<int>(mine.size()), MPI_DOUBLE, all.data(),
                  static_cast<int>(mine.size()), MPI_DOUBLE, MPI_COMM_WORLD);
    return all;
  }

private:
  void send_chunks_bcast(char* data, std::uint64_t n, int from) const {
    constexpr std::uint64_t chunk = 1ull << 30;
    for (std::uint64_t at = 0; at < n; at += chunk)
      MPI_Bcast(data + at, static_cast<int>(std::min(chunk, n - at)), MPI_CHAR, from, MPI_COMM_WORLD);
  }
  int rank_ = 0, size_ = 1;
};

struct Args {
  std::string threads_from;  ///< set by add_threads_option
  std::string input;
  std::string output;
  std::string report;
  bool gather = false;
  bool quiet = false;
  bool no_split = false;
  CadSplitOptions split;  // --split-above
  cli::CadFlags cad;
  MeshWriteOptions write;  // --msh-version, --binary, --vtu-encoding, --compress
};

/// What the classification decided, as text: every rank compares its own with rank 0's.
std::string digest(const CadClassification& cls, const std::vector<CadSweepGroup>& groups) {
  std::string d = fmt::format("size {:a}; ", cls.size);
  for (std::size_t i = 0; i < cls.volumes.size(); ++i) {
    const CadVolumeClass& c = cls.volumes[i];
    d += fmt::format("{} {} {} {} {} {}; ", c.volume, c.sweepable, c.source, c.target,
                     i < cls.layers.size() ? cls.layers[i] : -1, c.linking.size());
  }
  for (const CadSweepGroup& g : groups) {
    d += "[";
    for (std::size_t v : g.volumes) d += fmt::format("{} ", v);
    d += fmt::format("{:a}]", g.cost);
  }
  return d;
}

/// This rank's OpenMP thread count (1 without OpenMP).
int openmp_threads() {
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

/// Per rank, the figures the report merges.
struct RankFigures {
  double import = 0.0, classify = 0.0, sweep = 0.0, groups = 0.0, hexes = 0.0, in_gmsh = 0.0;
  double threads = static_cast<double>(openmp_threads());
  std::vector<double> values() const { return {import, classify, sweep, groups, hexes, in_gmsh, threads}; }
};
constexpr std::size_t kFigures = 7;

struct Merged {
  CadSweepResult result;
  std::vector<int> rank_of_group;  // a split group: the rank of its surface stage
  std::vector<char> split;
  std::vector<int> rank_of_volume;         // the rank that filled each volume
  std::vector<std::vector<double>> ranks;  // per rank: RankFigures::values()
  double gather_seconds = 0.0, write_seconds = 0.0, total_seconds = 0.0;
  QualityReport quality;
  std::int64_t n_nodes = 0, n_hexes = 0;
  /// Without --gather rank 0 holds no mesh: the report takes the sizes above, and the blocks of
  /// the worst hexes from here (one per quality.worst).
  bool pieces = false;
  std::vector<Index> worst_block;
};

std::string report_json(const CadSweepSpec& spec, const Args& a, const Merged& m,
                        const std::vector<CadSweepGroup>& groups, double write_seconds) {
  SweepReportContext context;
  context.version = RIGIDSWEEP_VERSION;
  context.output_file = a.output;
  context.write_seconds = write_seconds;
  context.quality = &m.quality;
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(cad_sweep_report_json(spec, m.result, context));
  const CadClassification& cls = m.result.classification;
  if (m.pieces) {
    // What cad_sweep_report_json() reads from the mesh, which rank 0 does not hold here.
    j["hexes"]["nodes"] = m.n_nodes;
    j["hexes"]["hexes"] = m.n_hexes;
    if (j.contains("quality"))
      for (std::size_t k = 0; k < j["quality"]["worst"].size() && k < m.worst_block.size(); ++k) {
        const Index b = m.worst_block[k];
        if (b >= 0 && static_cast<std::size_t>(b) < cls.volumes.size())
          j["quality"]["worst"][k]["volume"] = cls.volumes[static_cast<std::size_t>(b)].name;
      }
  }
  const std::vector<int>& rank_of_volume = m.rank_of_volume;
  nlohmann::ordered_json jg = nlohmann::ordered_json::array();
  for (std::size_t g = 0; g < groups.size(); ++g) {
    nlohmann::ordered_json names = nlohmann::ordered_json::array(), ranks = nlohmann::ordered_json::array();
    for (std::size_t v : groups[g].volumes) {
      names.push_back(cls.volumes[v].name);
      ranks.push_back(rank_of_volume[v]);
    }
    nlohmann::ordered_json e = {{"group", g},
                                {"volumes", names},
                                {"cost", groups[g].cost},
                                {"rank", m.rank_of_group[g]},
                                {"split", m.split[g] != 0}};
    // A split group: "rank" ran its surface stage (and assembled it), "volume_ranks" filled its volumes.
    if (m.split[g]) e["volume_ranks"] = ranks;
    jg.push_back(e);
  }
  nlohmann::ordered_json jv = nlohmann::ordered_json::array();
  for (const CadVolumeReport& v : m.result.volumes) {
    std::size_t i = 0;
    while (i + 1 < cls.volumes.size() && cls.volumes[i].volume != v.classification.volume) ++i;
    jv.push_back({{"volume", v.classification.volume},
                  {"name", v.classification.name},
                  {"layers", v.layers},
                  {"hexes", v.hexes},
                  {"min_scaled_jacobian", v.min_scaled_jacobian},
                  {"rank", rank_of_volume[i]}});
  }
  const auto stage = [&](std::size_t k) {
    double mx = 0.0, sum = 0.0;
    for (const std::vector<double>& r : m.ranks) {
      mx = std::max(mx, r[k]);
      sum += r[k];
    }
    return nlohmann::ordered_json{{"max", mx}, {"sum", sum}};
  };
  nlohmann::ordered_json jr = nlohmann::ordered_json::array();
  for (std::size_t r = 0; r < m.ranks.size(); ++r)
    jr.push_back({{"rank", r},
                  {"groups", static_cast<long long>(m.ranks[r][3])},
                  {"hexes", static_cast<long long>(m.ranks[r][4])},
                  {"import", m.ranks[r][0]},
                  {"classify", m.ranks[r][1]},
                  {"sweep", m.ranks[r][2]},
                  {"in_gmsh", m.ranks[r][5]},
                  {"threads", static_cast<long long>(m.ranks[r][6])}});
  j["mpi"] = {{"ranks", m.ranks.size()},
              {"groups", jg},
              {"volumes", jv},
              {"stages",
               {{"import", stage(0)},
                {"classify", stage(1)},
                {"sweep", stage(2)},
                {"gather", m.gather_seconds},
                {"write", write_seconds}}},
              {"per_rank", jr},
              {"threads_from", a.threads_from},
              {"total", m.total_seconds}};
  return j.dump(2) + "\n";
}

void print_summary(const Args& a, const Merged& m, const std::vector<CadSweepGroup>& groups) {
  const CadClassification& cls = m.result.classification;
  fmt::print("{} sweep: {} on {} rank{}\n", kName, a.input, m.ranks.size(), m.ranks.size() == 1 ? "" : "s");
  fmt::print("  model         {} volume{} in {} group{}, size {}\n", cls.volumes.size(),
             cls.volumes.size() == 1 ? "" : "s", groups.size(), groups.size() == 1 ? "" : "s",
             cli::short_number(cls.size));
  const std::vector<int>& rank_of_volume = m.rank_of_volume;
  for (std::size_t g = 0; g < groups.size(); ++g)
    if (m.split[g])
      fmt::print("  group {}       split: {} volumes, surfaces on rank {}, interiors over the ranks\n", g,
                 groups[g].volumes.size(), m.rank_of_group[g]);
  for (const CadVolumeReport& v : m.result.volumes) {
    std::size_t i = 0;
    while (i + 1 < cls.volumes.size() && cls.volumes[i].volume != v.classification.volume) ++i;
    fmt::print("  volume '{}'  {} layers, {} hexes, min SJ {}, rank {}\n", v.classification.name, v.layers,
               v.hexes, cli::short_number(v.min_scaled_jacobian), rank_of_volume[i]);
  }
  double imax = 0.0, cmax = 0.0, smax = 0.0, ssum = 0.0;
  for (const std::vector<double>& r : m.ranks) {
    imax = std::max(imax, r[0]);
    cmax = std::max(cmax, r[1]);
    smax = std::max(smax, r[2]);
    ssum += r[2];
  }
  fmt::print("  hexes         {} hexes, {} nodes, scaled Jacobian min {} mean {}\n", m.n_hexes, m.n_nodes,
             cli::short_number(m.quality.scaled_jacobian.min),
             cli::short_number(m.quality.scaled_jacobian.mean));
  fmt::print(
      "  time          import {:.3f} s, classify {:.3f} s (max over ranks), sweep {:.3f} s max / {:.3f} s "
      "sum, "
      "gather {:.3f} s, write {:.3f} s, total {:.3f} s\n",
      imax, cmax, smax, ssum, m.gather_seconds, m.write_seconds, m.total_seconds);
  fmt::print("  wrote         {}{}\n", a.output, a.report.empty() ? "" : ", " + a.report);
}

/// Reads the groups rank `rank` sent (a count, then each group's index and result) into
/// `by_group`, starting at `at` and leaving it after them.
/// \throw Error for a group out of range or sent twice
void read_rank_groups(const Bytes& b, std::size_t& at, std::size_t rank,
                      std::vector<std::optional<CadSweepResult>>& by_group, const CadClassification& cls) {
  const std::uint64_t n = read_u64(b, at);
  for (std::uint64_t k = 0; k < n; ++k) {
    const std::uint64_t g = read_u64(b, at);
    if (g >= by_group.size() || by_group[g])
      throw Error(fmt::format("{}: rank {} sent group {} twice or out of range", kName, rank, g));
    by_group[g] = read_group_result(b, at, cls);
  }
}

int report_failure(const Comm& comm, const Failure& f) {
  if (comm.root()) {
    std::fflush(stdout);
    fmt::print(stderr, "{}: {}: {}\n", kName, f.code == 4 ? "internal error" : "error", f.message);
  }
  return f.code;
}

/// Without --gather (docs/MPI.md "Write"): every rank builds its own piece from the groups it swept
/// and measures it; rank 0 receives only the groups' reports and the pieces' quality reports, and
/// merges them. Then a two-phase write across ranks: every rank stages its files (rank 0 also the
/// master and the report), all agree, every rank renames its files into place, all agree again; a
/// rank whose rename failed makes every rank remove the files it had renamed.
int write_pieces(const Comm& comm, const CadSweepSpec& spec, const Args& a, const CadClassification& cls,
                 const std::vector<CadSweepGroup>& all_groups, const std::vector<std::size_t>& my_groups,
                 std::vector<CadSweepResult>&& my_results, Merged& m, const Stopwatch& total) {
  const Stopwatch gather_clock;
  m.pieces = true;
  const std::size_t n_groups = all_groups.size();
  // Every group's size and names, on every rank (each group is swept on one rank: the sums are
  // its rank's figures).
  constexpr std::size_t kSize = 5;
  std::vector<long long> sizes(kSize * n_groups, 0);
  Bytes names_bytes;
  write_u64(names_bytes, my_groups.size());
  for (std::size_t k = 0; k < my_groups.size() && k < my_results.size(); ++k) {
    const GroupSize s = group_size(my_results[k].mesh);
    long long* at = sizes.data() + kSize * my_groups[k];
    at[0] = s.corner_nodes;
    at[1] = s.nodes;
    at[2] = s.hexes;
    at[3] = s.blocks;
    at[4] = s.nodes_per_hex;
    write_group_names(names_bytes, my_groups[k], my_results[k].mesh);
  }
  comm.sum(sizes);
  const std::vector<Bytes> all_names = comm.allgather(names_bytes);

  MeshPart part;
  Bytes summary;  // to rank 0: per group its result without the mesh, then the piece's quality
  std::optional<Failure> failed = attempt([&] {
    std::vector<GroupSize> gs(n_groups);
    for (std::size_t g = 0; g < n_groups; ++g) {
      const long long* at = sizes.data() + kSize * g;
      gs[g] = GroupSize{at[0], at[1], at[2], at[3], at[4]};
    }
    std::vector<GroupNames> names(n_groups);
    for (const Bytes& b : all_names) {
      std::size_t at = 0;
      const std::uint64_t n = read_u64(b, at);
      for (std::uint64_t k = 0; k < n; ++k) {
        GroupNames gn;
        const std::uint64_t g = read_group_names(b, at, gn);
        if (g >= n_groups) throw Error(fmt::format("{}: a rank sent the names of group {}", kName, g));
        names[g] = std::move(gn);
      }
    }
    const GlobalLayout layout = global_layout(gs, cls);
    m.n_nodes = layout.n_nodes;
    m.n_hexes = layout.n_hexes;
    write_u64(summary, my_results.size());
    for (std::size_t k = 0; k < my_results.size(); ++k) {
      write_u64(summary, my_groups[k]);
      write_group_result(summary, without_mesh(my_results[k]));
    }
    part = build_part(std::move(my_results), my_groups, layout, names, cls, comm.rank(), comm.size());
    QualityReport q = hex_quality_report(part.mesh);
    const std::vector<Index> worst_block = globalize_quality(q, part.global_hex, part.mesh.block);
    write_quality(summary, q, worst_block);
  });
  if (const auto f = comm.agree(failed)) return report_failure(comm, *f);

  // ---- rank 0 merges the reports: the figures --gather gives, without the mesh ----
  std::vector<Bytes> all = comm.gather(std::move(summary));
  failed = attempt([&] {
    if (!comm.root()) return;
    std::vector<std::optional<CadSweepResult>> by_group(n_groups);
    std::vector<QualityReport> qualities;
    std::vector<std::vector<Index>> blocks;
    for (std::size_t r = 0; r < all.size(); ++r) {
      std::size_t at = 0;
      read_rank_groups(all[r], at, r, by_group, cls);
      blocks.emplace_back();
      qualities.push_back(read_quality(all[r], at, blocks.back()));
    }
    std::vector<CadSweepResult> parts;
    for (std::size_t g = 0; g < n_groups; ++g) {
      if (!by_group[g]) throw Error(fmt::format("{}: no rank sent group {}", kName, g));
      parts.push_back(std::move(*by_group[g]));
    }
    // Volumes' worst hexes are group-local: shifted by their group's first global hex (the mesh-less
    // concatenation cannot).
    std::vector<std::int64_t> group_of_volume(cls.volumes.size(), -1), hex_at(n_groups, 0);
    for (std::size_t g = 0; g < n_groups; ++g)
      for (std::size_t v : all_groups[g].volumes) group_of_volume[v] = static_cast<std::int64_t>(g);
    for (std::size_t g = 1; g < n_groups; ++g) {
      const long long* at = sizes.data() + kSize * (g - 1);
      hex_at[g] = hex_at[g - 1] + at[2];
    }
    m.result = concatenate_cad_results(std::move(parts), cls);
    for (CadVolumeReport& v : m.result.volumes) {
      std::size_t i = 0;
      while (i + 1 < cls.volumes.size() && cls.volumes[i].volume != v.classification.volume) ++i;
      if (v.worst_hex >= 0 && group_of_volume[i] >= 0)
        v.worst_hex += static_cast<Index>(hex_at[static_cast<std::size_t>(group_of_volume[i])]);
    }
    m.result.times.in_gmsh = 0.0;
    for (const std::vector<double>& r : m.ranks) m.result.times.in_gmsh += r[5];
    m.quality = merge_quality(qualities, blocks, QualityOptions{}.worst_count, m.worst_block);
    if (m.quality.n_inverted > 0)
      throw NoValidResultError(
          fmt::format("{} hexes are inverted; nothing was written", m.quality.n_inverted),
          m.quality.worst.empty() ? -1 : m.quality.worst.front().id);
    m.gather_seconds = gather_clock.seconds();
  });
  if (const auto f = comm.agree(failed)) return report_failure(comm, *f);

  // ---- the whole mesh's counts for Nemesis' global tables: the pieces share no node, so each is
  // the sum of the pieces' own (every piece carries every block, face group and node set) ----
  std::vector<long long> counts;
  std::size_t n_counts[4] = {0, 0, 0, 0};
  failed = attempt([&] {
    const MeshPart::Totals t = whole_mesh_totals(part.mesh, part.n_global_blocks);
    const std::vector<std::int64_t>* lists[4] = {&t.block_hexes, &t.surface_faces, &t.surface_nodes,
                                                 &t.node_set_nodes};
    for (std::size_t k = 0; k < 4; ++k) {
      n_counts[k] = lists[k]->size();
      counts.insert(counts.end(), lists[k]->begin(), lists[k]->end());
    }
  });
  if (const auto f = comm.agree(failed)) return report_failure(comm, *f);
  std::vector<long long> length{static_cast<long long>(counts.size())};
  comm.sum(length);
  failed = attempt([&] {
    if (length[0] != static_cast<long long>(counts.size()) * comm.size())
      throw Error(fmt::format("{}: the pieces disagree on their blocks and sets ({} counts on rank {})",
                              kName, counts.size(), comm.rank()));
  });
  if (const auto f = comm.agree(failed)) return report_failure(comm, *f);
  comm.sum(counts);
  {
    std::vector<std::int64_t>* lists[4] = {&part.totals.block_hexes, &part.totals.surface_faces,
                                           &part.totals.surface_nodes, &part.totals.node_set_nodes};
    std::size_t at = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      lists[k]->assign(counts.begin() + static_cast<std::ptrdiff_t>(at),
                       counts.begin() + static_cast<std::ptrdiff_t>(at + n_counts[k]));
      at += n_counts[k];
    }
  }

  // ---- phase 1: every rank stages its files; nothing is visible yet ----
  const Stopwatch write_clock;
  std::vector<StagedFiles> staged;
  failed = attempt([&] {
    staged.push_back(stage_part(a.output, part, a.write));
    if (comm.root()) staged.push_back(stage_master(a.output, part, a.write));
  });
  part = MeshPart();
  if (const auto f = comm.agree(failed)) return report_failure(comm, *f);
  m.write_seconds = comm.max(write_clock.seconds());
  m.total_seconds = total.seconds();
  failed = attempt([&] {
    if (!comm.root() || a.report.empty()) return;
    const std::string text = report_json(spec, a, m, all_groups, m.write_seconds);
    StagedFiles report;
    AtomicFile f(report.stage(a.report));
    f.stream() << text;
    f.commit();
    staged.push_back(std::move(report));
  });
  if (const auto f = comm.agree(failed)) return report_failure(comm, *f);

  // ---- phase 2: every rank renames its files into place; a failure anywhere undoes them all ----
  std::vector<fs::path> committed;
  failed = attempt([&] {
    for (StagedFiles& s : staged) {
      const std::vector<fs::path> targets = s.targets();
      s.commit();
      committed.insert(committed.end(), targets.begin(), targets.end());
    }
  });
  if (const auto f = comm.agree(failed)) {
    std::error_code ec;
    for (const fs::path& p : committed) fs::remove(p, ec);
    return report_failure(comm, *f);
  }
  if (comm.root() && !a.quiet) print_summary(a, m, all_groups);
  return 0;
}

int run_sweep(const Comm& comm, const CLI::App& sub, const Args& a) {
  const Stopwatch total;
  CadSweepSpec spec;
  // ---- what can be checked before reading anything (the same on every rank) ----
  std::optional<Failure> failed = attempt([&] {
    if (a.output.empty()) throw CliError("--output is required");
    const MeshFormat format = format_from_path(a.output);
    if (a.write.msh_version != 41 && a.write.msh_version != 22)
      throw CliError(fmt::format("--msh-version must be 22 or 41, got {}", a.write.msh_version));
    if (a.write.binary && format != MeshFormat::msh) throw CliError("--binary applies to .msh output only");
    if (!a.gather && format == MeshFormat::msh && a.write.msh_version != 41)
      throw CliError("partitioned .msh pieces are MSH 4.1: drop --msh-version 22, or add --gather");
    cli::check_vtu_write_flags(a.write, format);
    if (!a.gather && format != MeshFormat::pvtu && format != MeshFormat::msh && format != MeshFormat::exo)
      throw CliError(fmt::format(
          "without --gather the mesh is written in pieces, one per rank: -o must end in .pvtu (VTU pieces), "
          ".msh (partitioned MSH 4.1) or .exo (Nemesis), not '{}'; add --gather to write one file",
          a.output));
    if (format == MeshFormat::obj || format == MeshFormat::off || format == MeshFormat::svg)
      throw CliError(
          fmt::format("cannot write a hex mesh to '{}': use .msh, .vtu, .vtk, .inp or .exo", a.output));
    if (comm.root()) {
      cli::check_output_path(a.output, "output mesh");
      if (!a.report.empty()) cli::check_output_path(a.report, "report");
      cli::check_distinct_outputs({fs::path(a.output), fs::path(a.report)});
    }
    if (is_cad_file(a.input)) {
      spec.file = a.input;
    } else if (fs::path(a.input).extension() == ".json") {
      spec = read_cad_sweep_spec(a.input);
    } else {
      throw CliError(fmt::format(
          "'{}' is not a CAD file (.step .stp .iges .igs .brep) or a CAD sweep spec (.json)", a.input));
    }
    cli::bind_cad_flags(sub, a.cad, spec);
  });
  if (const auto f = comm.agree(failed)) return report_failure(comm, *f);

  // ---- import and classify, on every rank ----
  std::unique_ptr<CadSweepSession> session;
  RankFigures mine;
  failed = attempt([&] {
    session = std::make_unique<CadSweepSession>(spec);
    mine.import = session->classification().import_seconds;
    mine.classify = session->classification().classify_seconds;
  });
  if (const auto f = comm.agree(failed)) return report_failure(comm, *f);
  std::string decided = digest(session->classification(), session->groups());
  const std::string own = decided;
  comm.broadcast(decided, 0);
  failed = attempt([&] {
    if (decided != own)
      throw Error(fmt::format("rank {} classified '{}' differently from rank 0", comm.rank(), spec.file));
    session->check_sweepable();
  });
  if (const auto f = comm.agree(failed)) return report_failure(comm, *f);

  // ---- the plan: whole groups, and for a group too large for one rank's share its surface
  // stage on one rank (its owner) and its volumes' interiors over the ranks (docs/MPI.md) ----
  const std::vector<CadSweepGroup>& groups = session->groups();
  CadSplitOptions split_options = a.split;
  // Second-order nodes need the surface meshes and the whole group's mesh together: such groups stay whole.
  split_options.enabled = !a.no_split && spec.element == HexElement::hex8;
  const CadRankPlan plan =
      plan_cad_ranks(groups, session->classification().volumes.size(), comm.size(), split_options);
  // Failure keys in serial order: group by group; within a split group its surface stage (0), its
  // volumes in stack order (1 + position), its assembly (last).
  long long per_group = 2;
  for (const CadSweepGroup& g : groups)
    per_group = std::max(per_group, static_cast<long long>(g.volumes.size()) + 2);
  long long failed_key = LLONG_MAX;
  failed = std::nullopt;
  const auto run_item = [&](long long key, auto&& f) {
    if (key > failed_key) return;  // an earlier failure on this rank decides already
    if (auto e = attempt(f)) {
      failed = std::move(e);
      failed_key = key;
    }
  };
  std::map<std::size_t, Bytes> swept;            // group -> its result as bytes (whole, or assembled)
  std::map<std::size_t, CadGroupSurface> owned;  // split groups whose surface stage ran here
  std::vector<Bytes> to_fill(static_cast<std::size_t>(comm.size()));
  const Stopwatch sweep_clock;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    if (plan.group_rank[g] != comm.rank()) continue;
    run_item(static_cast<long long>(g) * per_group, [&] {
      if (!plan.split[g]) {
        CadSweepResult r = session->sweep_group(g);
        mine.hexes += static_cast<double>(r.mesh.n_hexes());
        mine.in_gmsh += r.times.in_gmsh;
        // As bytes (one block a group), not thousands of small objects kept alive between Gmsh's
        // allocations (holding the results themselves raised a rank's peak by a sixth).
        write_group_result(swept[g], r);
        return;
      }
      CadGroupSurface s = session->sweep_group_surfaces(g);
      mine.in_gmsh += s.times.in_gmsh;
      for (std::size_t p = 0; p < s.volumes.size(); ++p) {
        CadVolumeSurface& v = s.volumes[p];
        Bytes& b = to_fill[static_cast<std::size_t>(plan.volume_rank[v.volume])];
        write_u64(b, g);
        write_u64(b, p);
        write_volume_surface(b, v);
        CadVolumeSurface kept;  // the assembly reads only these
        kept.volume = v.volume;
        kept.interior_first = v.interior_first;
        v = std::move(kept);
      }
      owned[g] = std::move(s);
    });
  }
  // ---- split groups: each volume's surfaces to the rank that fills it, its interior back ----
  std::vector<Bytes> received = comm.exchange(std::move(to_fill));
  struct Fill {
    std::size_t group, position;
    CadVolumeSurface surface;
  };
  std::vector<Fill> fills;
  std::vector<Bytes> to_owner(static_cast<std::size_t>(comm.size()));
  run_item(-1, [&] {
    for (Bytes& b : received) {
      std::size_t at = 0;
      while (at < b.size()) {
        Fill f;
        f.group = read_u64(b, at);
        f.position = read_u64(b, at);
        f.surface = read_volume_surface(b, at, session->classification());
        if (f.group >= groups.size() || !plan.split[f.group])
          throw Error(fmt::format("{}: rank {} was sent a volume of group {}", kName, comm.rank(), f.group));
        fills.push_back(std::move(f));
      }
      Bytes().swap(b);
    }
  });
  std::sort(fills.begin(), fills.end(), [](const Fill& x, const Fill& y) {
    return std::pair(x.group, x.position) < std::pair(y.group, y.position);
  });
  for (Fill& f : fills)
    run_item(static_cast<long long>(f.group) * per_group + 1 + static_cast<long long>(f.position), [&] {
      const CadVolumeInterior v =
          sweep_volume_interior(session->spec(), session->classification(), f.surface);
      f.surface = CadVolumeSurface();
      mine.hexes += static_cast<double>(v.hexes.size());
      Bytes& b = to_owner[static_cast<std::size_t>(plan.group_rank[f.group])];
      write_u64(b, f.group);
      write_u64(b, f.position);
      write_volume_interior(b, v);
    });
  fills.clear();
  received = comm.exchange(std::move(to_owner));
  std::map<std::size_t, std::vector<CadVolumeInterior>> interiors;
  run_item(-1, [&] {
    for (Bytes& b : received) {
      std::size_t at = 0;
      while (at < b.size()) {
        const std::uint64_t g = read_u64(b, at);
        read_u64(b, at);  // its position: the assembly orders by the volumes' first hexes
        if (!owned.count(g))
          throw Error(fmt::format("{}: rank {} was sent an interior of group {}", kName, comm.rank(), g));
        interiors[g].push_back(read_volume_interior(b, at, session->classification()));
      }
      Bytes().swap(b);
    }
  });
  for (auto& [g, s] : owned) {
    // A volume that failed elsewhere sent nothing: that failure is agreed on below.
    if (interiors[g].size() != s.volumes.size()) continue;
    run_item(static_cast<long long>(g) * per_group + per_group - 1, [&] {
      CadSweepResult r = assemble_cad_group(std::move(s), std::move(interiors[g]), session->classification());
      write_group_result(swept[g], r);
    });
  }
  owned.clear();
  interiors.clear();
  std::vector<std::size_t> my_groups;
  for (const auto& [g, b] : swept) my_groups.push_back(g);
  Bytes bytes;  // --gather: every group's result, for rank 0
  write_u64(bytes, my_groups.size());
  std::vector<Bytes> own_groups;           // without --gather: per group, read back for its piece
  std::vector<CadSweepResult> my_results;  // without --gather, once Gmsh is closed
  for (auto& [g, b] : swept) {
    if (a.gather) {
      write_u64(bytes, g);
      bytes.insert(bytes.end(), b.begin(), b.end());
    } else {
      own_groups.push_back(std::move(b));
    }
    Bytes().swap(b);
  }
  swept.clear();
  const long long failed_group = failed_key;
  mine.sweep = sweep_clock.seconds();
  mine.groups = 0.0;
  for (std::size_t g = 0; g < groups.size(); ++g)
    if (plan.group_rank[g] == comm.rank()) mine.groups += 1.0;
  if (const auto f = comm.agree(failed, failed_group)) return report_failure(comm, *f);
  const CadClassification cls = session->classification();
  const std::vector<CadSweepGroup> all_groups = groups;
  session.reset();  // Gmsh is not needed any more
  if (!a.gather) {
    // This rank's own groups back from their bytes, for its piece.
    failed = attempt([&] {
      for (Bytes& b : own_groups) {
        std::size_t at = 0;
        my_results.push_back(read_group_result(b, at, cls));
        Bytes().swap(b);
      }
    });
    if (const auto f = comm.agree(failed)) return report_failure(comm, *f);
  }

  // ---- the report's figures of every rank ----
  const std::vector<double> figures = comm.allgather(mine.values());
  Merged m;
  m.rank_of_group = plan.group_rank;
  m.split = plan.split;
  m.rank_of_volume = plan.volume_rank;
  for (int r = 0; r < comm.size(); ++r)
    m.ranks.emplace_back(
        figures.begin() + static_cast<std::ptrdiff_t>(kFigures * static_cast<std::size_t>(r)),
        figures.begin() + static_cast<std::ptrdiff_t>(kFigures * static_cast<std::size_t>(r + 1)));
  if (!a.gather)
    return write_pieces(comm, spec, a, cls, all_groups, my_groups, std::move(my_results), m, total);

  // ---- --gather: to rank 0, concatenated in group order, checked, written as one file ----
  const Stopwatch gather_clock;
  std::vector<Bytes> all = comm.gather(std::move(bytes));
  failed = attempt([&] {
    if (!comm.root()) return;
    std::vector<std::optional<CadSweepResult>> by_group(all_groups.size());
    for (std::size_t r = 0; r < all.size(); ++r) {
      std::size_t at = 0;
      read_rank_groups(all[r], at, r, by_group, cls);
      Bytes().swap(all[r]);
    }
    std::vector<CadSweepResult> parts;
    for (std::size_t g = 0; g < by_group.size(); ++g) {
      if (!by_group[g]) throw Error(fmt::format("{}: no rank sent group {}", kName, g));
      parts.push_back(std::move(*by_group[g]));
    }
    m.result = concatenate_cad_results(std::move(parts), cls);
    m.result.times.in_gmsh = 0.0;
    for (const std::vector<double>& r : m.ranks) m.result.times.in_gmsh += r[5];
    const HexMesh& mesh = m.result.mesh;
    m.n_nodes = mesh.n_nodes();
    m.n_hexes = mesh.n_hexes();
    m.gather_seconds = gather_clock.seconds();
    m.quality = hex_quality_report(mesh);
    if (m.quality.n_inverted > 0)
      throw NoValidResultError(
          fmt::format("{} hexes are inverted; nothing was written", m.quality.n_inverted),
          m.quality.worst.empty() ? -1 : m.quality.worst.front().id);
    const Stopwatch write_clock;
    cli::StagedOutputs staged;
    staged.write(a.output, [&](const fs::path& p) { write_hex_mesh(p, mesh, a.write); });
    m.write_seconds = write_clock.seconds();
    m.total_seconds = total.seconds();
    if (!a.report.empty()) {
      const std::string text = report_json(spec, a, m, all_groups, m.write_seconds);
      staged.write(a.report, [&](const fs::path& p) {
        AtomicFile f(p);
        f.stream() << text;
        f.commit();
      });
    }
    staged.commit_all();
  });
  if (const auto f = comm.agree(failed)) return report_failure(comm, *f);
  if (comm.root() && !a.quiet) print_summary(a, m, all_groups);
  return 0;
}

/// MPI_Init / MPI_Finalize around the run, whatever happens.
struct MpiRuntime {
  MpiRuntime(int& argc, char**& argv) { MPI_Init(&argc, &argv); }
  ~MpiRuntime() { MPI_Finalize(); }
  MpiRuntime(const MpiRuntime&) = delete;
  MpiRuntime& operator=(const MpiRuntime&) = delete;
};

int run(int argc, char** argv) {
  const Comm comm;
  CLI::App app{"rigidsweep-mpi: the CAD sweep of an assembly across MPI ranks (docs/MPI.md)", kName};
  app.require_subcommand(1);
  app.footer(
      "\nExample: mpirun -np 4 rigidsweep-mpi sweep assembly.step -o out.msh --gather --report r.json\n"
      "Exit codes as rigidsweep's: 0 ok, 1 invalid input, 2 no valid result, 3 I/O error, 4 internal.");
  Args a;
  // Given before the subcommand, as rigidsweep's: its callback runs before the subcommand's.
  cli::add_threads_option(
      app, a.threads_from, "OpenMP's default",
      "OpenMP threads of each rank (default: OMP_NUM_THREADS, else OpenMP's default for the rank, "
      "which under mpirun's binding to cores can be one; the results are the same for any count). "
      "Give it before the subcommand: rigidsweep-mpi --threads 1 sweep ...");
  CLI::App* sub = app.add_subcommand(
      "sweep", "Sweep every volume of a CAD assembly: groups of touching volumes are shared over the ranks");
  sub->add_option("FILE", a.input, "CAD file (.step .stp .iges .igs .brep) or a CAD sweep spec (.json)")
      ->required()
      ->type_name("FILE");
  sub->add_option("-o,--output", a.output,
                  "Hex mesh (.msh .vtu .vtk .inp .exo) with --gather (rank 0 writes it); else X.pvtu, X.msh "
                  "or X.exo: a piece per rank")
      ->required()
      ->type_name("FILE");
  sub->add_flag(
      "--gather", a.gather,
      "Write one ordinary file (from rank 0); without it -o X.pvtu, X.msh or X.exo writes one piece "
      "per rank (docs/MPI.md)");
  sub->add_option("--report", a.report, "JSON report: the sweep's, with every rank's figures under \"mpi\"")
      ->type_name("FILE");
  sub->add_flag("-q,--quiet", a.quiet, "Print only errors");
  sub->add_flag(
      "--no-split", a.no_split,
      "Sweep every group whole on one rank (default: a group whose cost exceeds --split-above x its "
      "share has its surfaces meshed on one rank and its volumes' interiors filled across the ranks; "
      "hex8 only)");
  sub->add_option("--split-above", a.split.above_share,
                  "Split a group of two or more volumes when its cost exceeds this x (total cost / ranks)")
      ->default_str("1")
      ->check(CLI::PositiveNumber);
  const std::string out_group = "Output";
  sub->add_option("--msh-version", a.write.msh_version, "MSH version of .msh output: 41 or 22 (--gather)")
      ->default_str("41")
      ->group(out_group);
  sub->add_flag("--binary", a.write.binary, "Binary .msh output (one file or the pieces)")->group(out_group);
  cli::add_vtu_write_flags(*sub, a.write, out_group);
  cli::add_cad_flags(*sub, a.cad);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return comm.root() ? app.exit(e) : 0;
    if (comm.root())
      fmt::print(stderr, "{}: error: {}\nRun '{} --help' or '{} sweep --help' for usage.\n", kName, e.what(),
                 kName, kName);
    return 1;
  }
  return run_sweep(comm, *sub, a);
}

}  // namespace
}  // namespace rigidsweep::mpi

int main(int argc, char** argv) {
  const rigidsweep::mpi::MpiRuntime mpi(argc, argv);
  return rigidsweep::mpi::run(argc, argv);
}
