#pragma once
// The quality report of the whole mesh from the reports of its parts (docs/MPI.md "The report"),
// so that rank 0 needs no mesh but its own piece: each rank measures its piece and renumbers the
// report's element ids to global ids; rank 0 merges them.
#include <cstdint>
#include <rigidsweep/quality/report.hpp>
#include <span>
#include <vector>

namespace rigidsweep::mpi {

/// A part's report with its element ids made global (`global_hex[local id]`): arg-min / arg-max,
/// the worst elements (and their tags, id + 1, as hex_quality_report() gives them), the layers'
/// worst, the curved hexes. `block` (per local hex, may be empty) gives the worst elements' blocks,
/// returned in the same order as report.worst.
std::vector<Index> globalize_quality(QualityReport& report, std::span<const std::int64_t> global_hex,
                                     std::span<const Index> block);

/// One report of all parts (globalized): counts and histograms summed, minima and maxima the
/// extreme value (ties to the smaller global id, the first one as hex_quality_report() picks it),
/// means weighted by element counts, the worst `worst_count` elements by (value, id) with their
/// blocks in `worst_block` (parallel to `blocks`, per part), layers merged by layer index.
QualityReport merge_quality(std::span<const QualityReport> parts, std::span<const std::vector<Index>> blocks,
                            int worst_count, std::vector<Index>& worst_block);

}  // namespace rigidsweep::mpi
