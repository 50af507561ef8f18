// A corrupt tile database: any file is loaded as a map (its tiles, keypoints, descriptors
// and R*Tree) or refused with an Error naming it; never read past a blob.
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "fuzz.h"
#include "skyfix/core/base/diagnostics.h"
#include "skyfix/estimators/localization/map_store.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace skyfix;
  static const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("skyfix_tile_db_fuzz_" + std::to_string(::getpid()) + ".db");
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    if (is_map_database(file)) {
      (void)describe_map_store(file);
      (void)query_map_store(file, -1e9, -1e9, 1e9, 1e9);
      const MapDatabase db = load_map_store(file, /*with_images=*/true);
      for (const auto& t : db.tiles)
        FUZZ_CHECK(t.features.descriptors.empty() ||
                       t.features.descriptors.rows == static_cast<int>(t.features.keypoints.size()),
                   "one descriptor row per keypoint");
    }
  } catch (const Error&) {
  }
  std::filesystem::remove(file);
  return 0;
}
