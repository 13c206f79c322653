// Where the tests find the source tree, the real sequences (../shared/data)
// and the built tools. The paths are compiled into one generated file of the
// build folder (test_paths.cc, from tests/test_paths.cc.in), not passed as
// compile definitions to every test: with absolute paths in their flags, no
// test object could come from ccache in a clone in another folder.
#pragma once

namespace slamdb::test {

// The project's source tree (schema/, config/, tests/fixtures/, data/).
const char* SourceDir();
// The real sequences; the folder may be absent (tests then skip).
const char* SharedDataDir();
// build/tools, where the slamdb_* executables are (the SLAMDB_TOOLS_DIR
// environment variable, which ctest sets, wins when it is set).
const char* ToolsDir();

}  // namespace slamdb::test

#define SLAMDB_SOURCE_DIR (::slamdb::test::SourceDir())
#define SLAMDB_SHARED_DATA_DIR (::slamdb::test::SharedDataDir())
#define SLAMDB_TOOLS_DIR (::slamdb::test::ToolsDir())
