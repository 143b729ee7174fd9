#pragma once
// Typed exceptions of the library. The library never prints or exits; the CLI maps each kind to an
// exit code (docs/EXIT_CODES.md): invalid input 1, no valid result 2, I/O 3.
#include <cstdint>
#include <stdexcept>
#include <string>

namespace rigidsweep {

enum class ErrorKind { invalid_input, no_valid_result, io, internal };

/// Base of every exception the library throws; what() is a complete sentence for a user.
class Error : public std::runtime_error {
public:
  explicit Error(const std::string& message, ErrorKind kind = ErrorKind::internal)
      : std::runtime_error(message), kind_(kind) {}
  ErrorKind kind() const noexcept { return kind_; }

private:
  ErrorKind kind_;
};

/// Bad arguments or option values (a negative ω, an unknown method, zero layers).
class InvalidInputError : public Error {
public:
  explicit InvalidInputError(const std::string& message) : Error(message, ErrorKind::invalid_input) {}
};

/// A file that cannot be parsed; what() reads "FILE:LINE: what is wrong" (line 0 when unknown).
class ParseError : public InvalidInputError {
public:
  ParseError(std::string file, std::int64_t line, const std::string& what)
      : InvalidInputError(line > 0 ? file + ":" + std::to_string(line) + ": " + what : file + ": " + what),
        file_(std::move(file)),
        line_(line) {}
  const std::string& file() const noexcept { return file_; }
  std::int64_t line() const noexcept { return line_; }

private:
  std::string file_;
  std::int64_t line_;
};

/// A mesh that breaks an invariant (index out of range, zero-area or non-manifold element...).
/// element() / vertex() name the offending entity (0-based), or -1.
class InvalidMeshError : public InvalidInputError {
public:
  explicit InvalidMeshError(const std::string& message, std::int64_t element = -1, std::int64_t vertex = -1)
      : InvalidInputError(message), element_(element), vertex_(vertex) {}
  std::int64_t element() const noexcept { return element_; }
  std::int64_t vertex() const noexcept { return vertex_; }

private:
  std::int64_t element_;
  std::int64_t vertex_;
};

/// Handles that cannot be honoured (out of range, duplicated with different targets, a component
/// without enough handles).
class HandleError : public InvalidInputError {
public:
  explicit HandleError(const std::string& message) : InvalidInputError(message) {}
};

/// The computation ran but no valid result exists or was found (an element that must invert, a
/// factorisation that is not positive definite, a non-finite result).
class NoValidResultError : public Error {
public:
  explicit NoValidResultError(const std::string& message, std::int64_t element = -1)
      : Error(message, ErrorKind::no_valid_result), element_(element) {}
  std::int64_t element() const noexcept { return element_; }

private:
  std::int64_t element_;
};

/// A sparse factorisation or solve failed; what() gives the cause and the vertices concerned.
class SolverError : public NoValidResultError {
public:
  explicit SolverError(const std::string& message) : NoValidResultError(message) {}
};

/// A file could not be opened, written or renamed into place.
class IoError : public Error {
public:
  explicit IoError(const std::string& message) : Error(message, ErrorKind::io) {}
};

}  // namespace rigidsweep
