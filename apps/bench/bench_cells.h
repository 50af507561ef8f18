// The bench's cells: its data sets loaded (worlds generated, photos' truth read), the matrix
// planned as tasks (one per data set and feature kind, which builds the map once, and one per
// rotation study), and the tasks run on a pool of threads. Photo cells run the data set's
// pipeline through the engine; rendered cells run map_benchmark.h's run_cell.
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "skyfix/apps/bench/bench_config.h"

namespace skyfix::cli::bench {

// Set by Ctrl-C (and by the bench's SIGTERM): running pipelines and workers stop.
extern std::atomic<bool> g_bench_stop;

// A real-photo data set: the photos' truth, in the map's UTM zone.
struct PhotoSet {
  DatasetSection section;
  std::map<std::string, geo::LatLon> truth;  // by file name
};

struct LoadedDataset {
  BenchDataset data;
  std::shared_ptr<GeoRaster> source;  // the query raster
  std::optional<PhotoSet> photos;     // set: a real-photo data set (data.queries empty)
  double radius_m = 0;                // a fix within this of the truth is localized
};

// The first file a data set names that does not exist ("" when all do).
std::string missing_file(const DatasetSection& ds);
LoadedDataset load_dataset(const std::string& name, const DatasetSection& ds, sim::QueryOptions q, double radius_m);

// Cells, grouped by (data set, feature kind): the group builds the map database once.
struct CellGroup {
  const LoadedDataset* ds;
  std::string kind;
  std::vector<std::pair<std::string, std::string>> cells;  // matcher, filter
  std::size_t first = 0;                                    // index of its first cell
};
struct RotationTask {
  const LoadedDataset* ds;
  std::string kind;
};
struct CellPlan {
  std::vector<CellGroup> groups;
  std::vector<RotationTask> rotations;
  std::size_t cells = 0;
  std::size_t tasks() const { return groups.size() + rotations.size(); }
};
CellPlan plan_cells(const BenchConfig& c, const std::map<std::string, LoadedDataset>& loaded);

struct CellRun {
  std::vector<CellResult> cells;                   // in plan order; a cell not run has no dataset
  std::vector<std::vector<RotationResult>> rotation;  // per rotation task
  bool failed = false;                             // a task threw: `error`
  std::string error;
};
// Runs the plan on `jobs` threads (OpenCV single-threaded when more than one), saying each
// finished cell; stops early on a failure or g_bench_stop. Photo cells keep their fixes in
// out/fixes/.
CellRun run_cells(const CellPlan& plan, const BenchConfig& c, const fs::path& out, int jobs,
                  const std::function<void(const std::string&)>& say);

}  // namespace skyfix::cli::bench
