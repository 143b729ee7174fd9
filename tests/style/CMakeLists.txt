# Style checks (scripts/format --check: clang-format 14 with the repo's .clang-format). Both skip
# themselves (77) without clang-format-14 (Debian package clang-format, in scripts/packages.txt).
#  - style.clang_format: every tracked C++ file is formatted, and formatting it again changes nothing.
#  - style.clang_format_catches: the check fails, naming the file, on a file that is not formatted.
add_test(NAME style.clang_format COMMAND ${PROJECT_SOURCE_DIR}/scripts/format --check)
add_test(NAME style.clang_format_catches
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/catches_unformatted ${PROJECT_SOURCE_DIR}/scripts/format
          ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(style.clang_format style.clang_format_catches PROPERTIES
  SKIP_RETURN_CODE 77 LABELS style TIMEOUT 900)
