# cmake -DINCLUDE=<include folder> -P header_hygiene.cmake: fails if a public header names a
# detail namespace, includes fmt (a private dependency) or includes a private header of src/.
file(GLOB_RECURSE headers ${INCLUDE}/rigidsweep/*.hpp)
set(rules
  "detail::|a detail:: name"
  "namespace[ \t]+([A-Za-z_0-9]+::)*[A-Za-z_0-9]*detail[ \t{]|a detail namespace"
  "#[ \t]*include[ \t]*[<\"]fmt/|fmt"
  "#[ \t]*include[ \t]*[<\"]util/|a private header of src/util/")
set(failures 0)
foreach(header IN LISTS headers)
  file(STRINGS ${header} lines)
  file(RELATIVE_PATH name ${INCLUDE} ${header})
  set(n 0)
  foreach(line IN LISTS lines)
    math(EXPR n "${n} + 1")
    foreach(rule IN LISTS rules)
      string(REPLACE "|" ";" rule "${rule}")
      list(GET rule 0 pattern)
      list(GET rule 1 what)
      if(line MATCHES "${pattern}")
        message("${name}:${n}: ${what} in a public header: ${line}")
        math(EXPR failures "${failures} + 1")
      endif()
    endforeach()
  endforeach()
endforeach()
list(LENGTH headers count)
if(failures)
  message(FATAL_ERROR "${failures} problem(s) in the public headers")
endif()
message("${count} public headers: no detail names, no fmt, no private includes")
