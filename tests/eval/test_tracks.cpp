// The INTERACTION track reader: the shared samples, and broken copies made here.
#include "interplay/error.hpp"
#include "interplay/eval/tracks.hpp"
#include "support/test_support.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

namespace interplay {
namespace {

const char* kHeader = "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n";

TrackFile parse(const std::string& text) {
  std::istringstream in(text);
  return parseTrackCsv(in, "t.csv");
}

std::string errorOf(const std::string& text) {
  try {
    parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(TrackReader, ReadsTheSharedEp0Sample) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  const TrackFile f = readTrackCsv(test::sharedData("interaction/tracks/DR_USA_Intersection_EP0/vehicle_tracks_000.csv"));
  EXPECT_EQ(f.vehicles.size(), 74u);
  EXPECT_EQ(f.vehicle_rows, 14118u);
  EXPECT_EQ(f.pedestrian_rows, 0u);
  EXPECT_EQ(f.first_frame, 1);
  EXPECT_EQ(f.last_frame, 3007);
  EXPECT_EQ(f.rows_out_of_order, 0u);
  const Track& t1 = f.vehicles.front();
  EXPECT_EQ(t1.id, 1);
  EXPECT_EQ(t1.agent_type, "car");
  EXPECT_DOUBLE_EQ(t1.length_m, 4.15);
  EXPECT_DOUBLE_EQ(t1.points.front().x, 965.783);
  EXPECT_DOUBLE_EQ(t1.points.front().t_s(), 0.1);
  EXPECT_NEAR(t1.points.front().speed(), std::hypot(-6.7, 0.492), 1e-12);
  for (const Track& t : f.vehicles)
    for (std::size_t i = 1; i < t.points.size(); ++i) ASSERT_LT(t.points[i - 1].frame_id, t.points[i].frame_id);
}

TEST(TrackReader, ReadsEverySharedTrackFile) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  for (const char* rel : {"interaction/tracks/DR_USA_Intersection_EP0/vehicle_tracks_001.csv",
                          "interaction/tracks/DR_USA_Roundabout_FT/vehicle_tracks_000.csv",
                          "interaction/tracks/TestScenarioForScripts/vehicle_tracks_000.csv"}) {
    const TrackFile f = readTrackCsv(test::sharedData(rel));
    EXPECT_FALSE(f.vehicles.empty()) << rel;
    EXPECT_TRUE(f.warnings.empty()) << rel << ": " << (f.warnings.empty() ? "" : f.warnings.front());
  }
}

TEST(TrackReader, BrokenCopyOfTheSharedSampleNamesFileAndLine) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  std::ifstream in(test::sharedData("interaction/tracks/DR_USA_Intersection_EP0/vehicle_tracks_000.csv"));
  std::string line, text;
  for (int i = 0; i < 40 && std::getline(in, line); ++i) {
    if (i == 17) line.replace(line.find(",car,") + 5, 3, "abc");  // x of line 18 is no number
    text += line + "\n";
  }
  const auto path = std::filesystem::temp_directory_path() / ("interplay_broken_tracks_" + std::to_string(::getpid()) + ".csv");
  std::ofstream(path) << text;
  try {
    readTrackCsv(path.string());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string() + ":18: column 'x'"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

TEST(TrackReader, FrameIdsNearTheIntegerRangeAreAnErrorNotAnOverflow) {
  // Found by fuzz_track_csv: frame_id * 100 ms overflowed int64 (undefined behaviour).
  try {
    parse(std::string(kHeader) + "1,177777777777777777,100,car,1,2,0,0,0,4.5,1.8\n");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t.csv:2: frame_id 177777777777777777 or timestamp_ms 100 out of range"),
              std::string::npos)
        << e.what();
  }
}

TEST(TrackReader, FramesMayStartAtZeroAndColumnsMayBeReordered) {
  const TrackFile f = parse(
      "frame_id,track_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width,extra\n"
      "0,3,0,car,1,2,3,4,0.5,4.5,1.8,q\n"
      "1,3,100,car,1.3,2.4,3,4,0.5,4.5,1.8,q\n");
  ASSERT_EQ(f.vehicles.size(), 1u);
  EXPECT_EQ(f.first_frame, 0);
  EXPECT_EQ(f.vehicles[0].id, 3);
  EXPECT_DOUBLE_EQ(f.vehicles[0].points[1].x, 1.3);
  ASSERT_EQ(f.warnings.size(), 1u);
  EXPECT_NE(f.warnings[0].find("extra"), std::string::npos);
}

TEST(TrackReader, UnsortedRowsAreSortedAndCounted) {
  const TrackFile f = parse(std::string(kHeader) +
                            "1,2,200,car,2,0,10,0,0,4,2\n"
                            "2,1,100,car,9,9,0,0,0,4,2\n"
                            "1,1,100,car,1,0,10,0,0,4,2\n"
                            "1,3,300,car,3,0,10,0,0,4,2\n");
  ASSERT_EQ(f.vehicles.size(), 2u);
  EXPECT_EQ(f.rows_out_of_order, 1u);
  EXPECT_EQ(f.vehicles[0].points.front().frame_id, 1);
  EXPECT_EQ(f.vehicles[0].points.back().frame_id, 3);
  EXPECT_FALSE(f.warnings.empty());
}

TEST(TrackReader, PedestriansAreCountedNotUsed) {
  const TrackFile f = parse(std::string(kHeader) +
                            "1,1,100,car,1,0,10,0,0,4,2\n"
                            "2,1,100,pedestrian/bicycle,5,5,1,0,0,1,1\n"
                            "2,2,200,pedestrian/bicycle,5.1,5,1,0,0,1,1\n");
  EXPECT_EQ(f.vehicles.size(), 1u);
  EXPECT_EQ(f.pedestrian_tracks, 1u);
  EXPECT_EQ(f.pedestrian_rows, 2u);
  // The dataset's pedestrian files have no heading or size, and ids like "P1".
  const TrackFile p = parse("track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy\n"
                            "P1,1,100,pedestrian/bicycle,1,2,0.5,0\nP2,1,100,pedestrian/bicycle,3,2,0.5,0\n");
  EXPECT_TRUE(p.vehicles.empty());
  EXPECT_EQ(p.pedestrian_tracks, 2u);
}

TEST(TrackReader, FrameGapsAreCounted) {
  const TrackFile f = parse(std::string(kHeader) + "1,1,100,car,1,0,10,0,0,4,2\n1,4,400,car,4,0,10,0,0,4,2\n");
  EXPECT_EQ(f.frame_gaps, 2u);
}

// A duplicated row (an exact copy, anywhere in the file) is dropped, counted and warned about with
// the line of the first copy; the track is as if it had been written once.
TEST(TrackReader, DuplicateRowsAreDroppedAndCounted) {
  const std::string rows = "1,1,100,car,1,0,10,0,0,4,2\n1,2,200,car,2,0,10,0,0,4,2\n";
  const TrackFile clean = parse(kHeader + rows);
  const TrackFile f = parse(kHeader + rows + "1,1,100,car,1,0,10,0,0,4,2\n1,2,200,car,2,0,10,0,0,4,2\n1,2,200,car,2,0,10,0,0,4,2\n");
  EXPECT_EQ(clean.duplicate_rows, 0u);
  EXPECT_EQ(f.duplicate_rows, 3u);
  EXPECT_EQ(f.first_duplicate_line, 4u);
  ASSERT_EQ(f.vehicles.size(), 1u);
  ASSERT_EQ(f.vehicles[0].points.size(), 2u);
  EXPECT_EQ(f.vehicles[0].points[1].x, 2.0);
  EXPECT_EQ(f.frame_gaps, 0u);
  const bool warned = std::any_of(f.warnings.begin(), f.warnings.end(), [](const std::string& w) {
    return w.find("t.csv: 3 duplicate rows dropped") != std::string::npos && w.find("line 4") != std::string::npos;
  });
  EXPECT_TRUE(warned);
}

TEST(TrackReader, BadInputGivesClearErrors) {
  const std::string h = kHeader;
  EXPECT_NE(errorOf("").find("t.csv: empty file"), std::string::npos);
  EXPECT_NE(errorOf(h).find("t.csv: no rows"), std::string::npos);
  EXPECT_NE(errorOf("track_id,frame_id,timestamp_ms,agent_type,x,vx,vy\n").find("missing column 'y'"), std::string::npos);
  EXPECT_NE(errorOf("track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad\n1,1,100,car,1,1,1,1,1\n")
                .find("missing column 'length'"),
            std::string::npos);
  EXPECT_NE(errorOf(h + "1,1,100,car,1,0,10\n").find("t.csv:2: 7 fields, the header has 11"), std::string::npos);
  EXPECT_NE(errorOf(h + "1,1,100,car,1,zero,10,0,0,4,2\n").find("t.csv:2: column 'y': expected a number, got 'zero'"),
            std::string::npos);
  EXPECT_NE(errorOf(h + "1,1,100,car,1,nan,10,0,0,4,2\n").find("not finite"), std::string::npos);
  EXPECT_NE(errorOf(h + "1,1.5,100,car,1,0,10,0,0,4,2\n").find("column 'frame_id': expected an integer"), std::string::npos);
  EXPECT_NE(errorOf(h + "1,1,100,car,1,0,10,0,0,-4,2\n").find("length and width must be positive"), std::string::npos);
  EXPECT_NE(errorOf(h + "1,1,100,car,1,0,10,0,0,4,2\n1,1,100,car,2,0,10,0,0,4,2\n").find("has frame 1 twice with different values (also on line 2)"),
            std::string::npos);
  EXPECT_NE(errorOf(h + "1,1,100,car,1,0,10,0,0,4,2\n1,2,250,car,2,0,10,0,0,4,2\n").find("t.csv:3: timestamp_ms 250"),
            std::string::npos);
  EXPECT_NE(errorOf(h + "x1,1,100,car,1,0,10,0,0,4,2\n").find("vehicle track_id 'x1' is not an integer"), std::string::npos);
  EXPECT_NE(errorOf("\n" + h).find("the header must be the first line"), std::string::npos);
  try {
    readTrackCsv("/nonexistent/dir/tracks.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/tracks.csv: cannot be opened"), std::string::npos);
  }
}

TEST(TrackReader, SliceKeepsTheFirstSeconds) {
  const TrackFile f = parse(std::string(kHeader) + "1,1,100,car,1,0,10,0,0,4,2\n1,2,200,car,2,0,10,0,0,4,2\n"
                                                   "1,3,300,car,3,0,10,0,0,4,2\n2,3,300,car,9,0,10,0,0,4,2\n");
  const TrackFile s = sliceTracks(f, 0.1);
  ASSERT_EQ(s.vehicles.size(), 1u);
  EXPECT_EQ(s.vehicles[0].points.size(), 2u);
  EXPECT_EQ(s.last_frame, 2);
}

TEST(TrackReader, WindowKeepsTheTimesBetween) {
  const TrackFile f = parse(std::string(kHeader) + "1,1,100,car,1,0,10,0,0,4,2\n1,2,200,car,2,0,10,0,0,4,2\n"
                                                   "1,3,300,car,3,0,10,0,0,4,2\n2,4,400,car,9,0,10,0,0,4,2\n"
                                                   "2,5,500,car,9,0,10,0,0,4,2\n");
  const TrackFile w = windowTracks(f, 0.2, 0.4);
  ASSERT_EQ(w.vehicles.size(), 2u);
  EXPECT_EQ(w.vehicles[0].points.size(), 2u);  // 200 and 300 ms
  EXPECT_EQ(w.vehicles[0].points.front().timestamp_ms, 200);
  EXPECT_EQ(w.vehicles[1].points.size(), 1u);  // 400 ms
  EXPECT_EQ(w.first_frame, 2);
  EXPECT_EQ(w.last_frame, 4);
  const TrackFile late = windowTracks(f, 0.45, std::numeric_limits<double>::infinity());
  ASSERT_EQ(late.vehicles.size(), 1u);
  EXPECT_EQ(late.vehicles[0].id, 2);
  EXPECT_TRUE(windowTracks(f, 1.0, 2.0).vehicles.empty());
}

TEST(TrackReader, SidecarRoutes) {
  const auto path = std::filesystem::temp_directory_path() / ("interplay_sidecar_test_" + std::to_string(::getpid()) + ".json");
  std::ofstream(path) << R"({"tracks": [{"track_id": 4, "route": [1, 2, 3], "passing_orders": []}]})";
  const auto routes = readSidecarRoutes(path.string());
  ASSERT_EQ(routes.count(4), 1u);
  EXPECT_EQ(routes.at(4), (std::vector<LaneId>{1, 2, 3}));
  std::ofstream(path) << R"({"tracks": [{"track_id": "a"}]})";
  EXPECT_THROW(readSidecarRoutes(path.string()), InputError);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace interplay
