# Writes OUTPUT, a C++ source defining slamdb::FUNCTION() (default
# SchemaSql) that returns the text of INPUT (a file of schema/) as a raw
# string literal.
# Usage: cmake -DINPUT=slamdb.sql -DOUTPUT=schema_sql.cc [-DFUNCTION=Name]
#        -P embed_schema.cmake
if(NOT INPUT OR NOT OUTPUT)
  message(FATAL_ERROR "embed_schema.cmake needs -DINPUT=... and -DOUTPUT=...")
endif()
if(NOT FUNCTION)
  set(FUNCTION SchemaSql)
endif()
file(READ "${INPUT}" content)

# Pick a raw-string delimiter that does not occur in the text.
set(delimiter "slamdb_sql")
set(suffix 0)
string(FIND "${content}" ")${delimiter}\"" collision)
while(NOT collision EQUAL -1)
  math(EXPR suffix "${suffix} + 1")
  set(delimiter "slamdb_sql${suffix}")
  string(FIND "${content}" ")${delimiter}\"" collision)
endwhile()

get_filename_component(input_name "${INPUT}" NAME)
set(text "// Generated from schema/${input_name} by src/db/embed_schema.cmake. Do not edit.\n")
string(APPEND text "namespace slamdb {\n\n")
string(APPEND text "const char* ${FUNCTION}() {\n")
string(APPEND text "  return R\"${delimiter}(${content})${delimiter}\";\n")
string(APPEND text "}\n\n}  // namespace slamdb\n")

# Write through a temporary so an interrupted run never leaves a truncated file.
file(WRITE "${OUTPUT}.tmp" "${text}")
file(RENAME "${OUTPUT}.tmp" "${OUTPUT}")
