#pragma once
// One group's CAD sweep result as bytes, to send it from the rank that swept it to rank 0
// (docs/MPI.md): the mesh (nodes, hexes, second-order nodes, layers, blocks, face groups, node
// sets, cell fields), the CAD face of each group, the per-volume reports, times, notes and the
// second-order figures. Doubles are copied bit for bit, so a gathered mesh is the one swept.
#include <cstdint>
#include <rigidsweep/quality/report.hpp>
#include <rigidsweep/sweep/cad_session.hpp>
#include <rigidsweep/sweep/cad_sweep.hpp>
#include <vector>

#include "part.hpp"

namespace rigidsweep::mpi {

using Bytes = std::vector<std::uint8_t>;

/// Appends `r` to `out`. The volume reports' classification is not sent: the receiver has the
/// classification (every rank's is rank 0's) and restores it by volume tag.
void write_group_result(Bytes& out, const CadSweepResult& r);

/// Reads one result written by write_group_result() at `at` (moved past it).
/// \throw Error (internal) for truncated or malformed bytes
CadSweepResult read_group_result(const Bytes& in, std::size_t& at, const CadClassification& cls);

/// A split group's pieces (docs/MPI.md "Split groups"): one volume's surface data, from the
/// group's owner to the rank that fills it, and the volume's interior, back to the owner.
void write_volume_surface(Bytes& out, const CadVolumeSurface& s);
CadVolumeSurface read_volume_surface(const Bytes& in, std::size_t& at, const CadClassification& cls);
void write_volume_interior(Bytes& out, const CadVolumeInterior& v);
CadVolumeInterior read_volume_interior(const Bytes& in, std::size_t& at, const CadClassification& cls);

/// A quality report (without per-element metrics), doubles bit for bit, and `worst_block` (the
/// blocks of its worst elements), for the merged report of the pieces (apps/mpi/quality_merge.hpp).
void write_quality(Bytes& out, const QualityReport& q, const std::vector<Index>& worst_block);
QualityReport read_quality(const Bytes& in, std::size_t& at, std::vector<Index>& worst_block);

/// A group's result without its mesh (only its kind of hexes): the volume reports, times, notes,
/// what the report needs from a group that rank 0 does not hold.
CadSweepResult without_mesh(const CadSweepResult& r);

/// Group `g`'s face group and node set names (every rank needs every group's: part.hpp).
void write_group_names(Bytes& out, std::uint64_t g, const HexMesh& m);
/// \returns the group's index; `names` filled
std::uint64_t read_group_names(const Bytes& in, std::size_t& at, GroupNames& names);

void write_u64(Bytes& out, std::uint64_t v);
std::uint64_t read_u64(const Bytes& in, std::size_t& at);

}  // namespace rigidsweep::mpi
