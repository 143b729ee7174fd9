#pragma once
// One group's CAD sweep result as bytes, to send it from the rank that swept it to rank 0
// (docs/MPI.md): the mesh (nodes, hexes, second-order nodes, layers, blocks, face groups, node
// sets, cell fields), the CAD face of each group, the per-volume reports, times, notes and the
// second-order figures. Doubles are copied bit for bit, so a gathered mesh is the one swept.
#include <cstdint>
#include <rigidsweep/sweep/cad_sweep.hpp>
#include <vector>

namespace rigidsweep::mpi {

using Bytes = std::vector<std::uint8_t>;

/// Appends `r` to `out`. The volume reports' classification is not sent: the receiver has the
/// classification (every rank's is rank 0's) and restores it by volume tag.
void write_group_result(Bytes& out, const CadSweepResult& r);

/// Reads one result written by write_group_result() at `at` (moved past it).
/// \throw Error (internal) for truncated or malformed bytes
CadSweepResult read_group_result(const Bytes& in, std::size_t& at, const CadClassification& cls);

void write_u64(Bytes& out, std::uint64_t v);
std::uint64_t read_u64(const Bytes& in, std::size_t& at);

}  // namespace rigidsweep::mpi
