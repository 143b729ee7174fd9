#pragma once
// Streamed hex mesh output (docs/SWEEP.md "Streaming"): binary MSH 4.1 or VTU with
// raw appended data, written as the layers come, or Exodus II by blocks of layers (libexodusii's
// partial writes; the same mesh as write_hex_mesh(), not necessarily the same bytes). Every size is known
// from the layout, so each layer's bytes go straight to their final place in the file; the bytes are those
// write_hex_mesh() writes for the same mesh (the same groups and cell arrays). Atomic like every
// writer: a temporary renamed in end(), removed if the writer is destroyed before.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <rigidsweep/io/mesh_io.hpp>
#include <rigidsweep/mesh/hex_stream.hpp>
#include <string>

namespace rigidsweep {

/// Why `path` with `options` cannot be streamed ("" when it can): only .msh (binary 4.1), .vtu
/// (appended, uncompressed) and .exo (in a build with Exodus) stream; the message names what to use
/// instead.
std::string hex_stream_refusal(const std::filesystem::path& path, const MeshWriteOptions& options);

class HexStreamWriter final : public HexLayerSink {
public:
  /// \throw InvalidInputError (hex_stream_refusal()), IoError if the temporary cannot be made
  HexStreamWriter(std::filesystem::path path, const MeshWriteOptions& options = {});
  ~HexStreamWriter() override;
  HexStreamWriter(const HexStreamWriter&) = delete;
  HexStreamWriter& operator=(const HexStreamWriter&) = delete;

  /// \throw InvalidInputError for a layout the format cannot hold (tags past 32 bits, bad names)
  void begin(const HexStreamLayout& layout) override;
  /// \throw InvalidInputError out of order or of the wrong size; InvalidMeshError for a
  ///   non-finite coordinate (naming the node); IoError (disk full)
  void nodes(Index node_layer, std::span<const Vec3> x) override;
  void hexes(const HexLayerBlock& block) override;
  /// \throw InvalidInputError if a layer is missing; IoError
  void end() override;

  /// Bytes of the finished file (known from begin(); for .exo after end()).
  std::uint64_t size() const noexcept;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rigidsweep
