// Tests for runtime/event_log: each line is in the file as soon as Write returns (no
// buffering in the process, so a kill loses nothing written), and a file that cannot be
// made is an OutputError naming it.
#include "runtime/event_log.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/files.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

TEST(EventLogTest, EachLineIsInTheFileWhenWriteReturns) {
  test::TempDir dir;
  const auto path = dir.path() / "events.jsonl";
  EventLog log(path);
  log.Write(R"({"type":"window","t":0.96})");
  EXPECT_EQ(ReadTextFile(path), "{\"type\":\"window\",\"t\":0.96}\n");  // read while the log is still open
  log.Write(R"({"type":"trigger","t":1.46})");
  log.Sync();
  EXPECT_EQ(ReadTextFile(path), "{\"type\":\"window\",\"t\":0.96}\n{\"type\":\"trigger\",\"t\":1.46}\n");
  EXPECT_EQ(log.lines(), 2);
}

TEST(EventLogTest, AFileThatCannotBeMadeIsAnErrorNamingIt) {
  test::ExpectThrowNaming<OutputError>([] { EventLog log("/nonexistent/dir/events.jsonl"); },
                                       {"/nonexistent/dir/events.jsonl", "cannot create the events file"});
}

}  // namespace
}  // namespace skyear
