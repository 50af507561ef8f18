// The map a TileMatcher reads: its header always, its tiles on demand. One interface over a
// map built in memory (MapDatabase, in_memory_map) and a tile database opened from disk
// (MapStore, map_store.h), so that a map larger than memory is searched the same way.
//
//   std::shared_ptr<const TileMap> map = MapStore::open("area.db");   // or in_memory_map(db)
//   for (int id : map->tiles_near({e, n}, 200)) {
//     std::shared_ptr<const MapTile> t = map->tile(id);   // read, or from the cache
//     ...
//   }
//
// Every method may be called from any thread. A tile stays valid for as long as its
// shared_ptr is held, whatever the cache evicts meanwhile.
#pragma once

#include <memory>
#include <vector>

#include "skyfix/estimators/localization/global_index.h"
#include "skyfix/estimators/localization/map_database.h"

namespace skyfix {

class TileMap {
 public:
  virtual ~TileMap() = default;
  virtual const MapInfo& info() const = 0;
  // Tiles in the map; their ids are 0 .. size() - 1.
  virtual int size() const = 0;
  // Tile `id` with its features (and pixels, when the map keeps them). Throws Error for an id
  // out of range or a tile that cannot be read.
  virtual std::shared_ptr<const MapTile> tile(int id) const = 0;
  // Tiles whose extent comes within `radius_m` of `utm` (E, N), nearest centre first.
  virtual std::vector<int> tiles_near(const Eigen::Vector2d& utm, double radius_m) const = 0;
  // The compact per-tile codes that rank tiles for a global search; null when the map has none.
  virtual const GlobalIndex* global_index() const { return nullptr; }
  // Whether the map keeps its tiles' pixels (the dense check, match pictures).
  virtual bool has_images() const = 0;
  // Tile `id`'s pixels (empty when the map keeps none): the tile's own when tile() carries them,
  // else read now. Throws Error for an id out of range or pixels that do not decode.
  virtual cv::Mat tile_image(int id) const = 0;
};

// A map in memory as a TileMap: no copy, tiles are the database's own.
std::shared_ptr<const TileMap> in_memory_map(std::shared_ptr<const MapDatabase> db);

}  // namespace skyfix
