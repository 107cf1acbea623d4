// Tests for calibrate/audio_set: which background recording each window heard
// (WindowRecordings), on hand-made pieces with the window layout's arithmetic.
#include "calibrate/audio_set.h"

#include <gtest/gtest.h>

namespace skyear {
namespace {

TEST(AudioSetTest, EachWindowNamesTheRecordingItHeardLongest) {
  const WindowLayout layout{1000, 1000, 500};  // 1 s windows every 0.5 s
  // Recording 7 until 1.2 s, then 3 (a 0.1 s crossfade from 1.1 s) until 2.6 s, then 5.
  // The lead-in piece begins before the audio.
  const std::vector<SegmentPiece> pieces = {
      {7, 0, -500, 1700, 0, 1.0}, {3, 0, 1100, 1500, 100, 1.0}, {5, 0, 2600, 2000, 0, 1.0}};
  // Windows [0, 1) 7; [0.5, 1.5) 7 (0.7 s against 0.4 s); [1, 2) 3; [1.5, 2.5) 3; [2, 3) 3
  // (0.6 s against 0.4 s); [2.5, 3.5) 5; [3, 4) 5.
  EXPECT_EQ(WindowRecordings(pieces, layout, 7), (std::vector<int64_t>{7, 7, 3, 3, 3, 5, 5}));
  // Past the last piece nothing was heard.
  EXPECT_EQ(WindowRecordings(pieces, layout, 11)[9], 5);  // [4.5, 5.5): 0.1 s of it
  EXPECT_EQ(WindowRecordings(pieces, layout, 11)[10], -1);
  EXPECT_TRUE(WindowRecordings({}, layout, 2) == (std::vector<int64_t>{-1, -1}));
}

}  // namespace
}  // namespace skyear
