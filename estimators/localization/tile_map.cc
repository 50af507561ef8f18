#include "skyfix/estimators/localization/tile_map.h"

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {
namespace {

class InMemoryMap final : public TileMap {
 public:
  explicit InMemoryMap(std::shared_ptr<const MapDatabase> db) : db_(std::move(db)) {
    if (!db_) throw Error("map: no database");
    images_ = !db_->tiles.empty();
    for (const auto& t : db_->tiles) images_ = images_ && !t.image.empty();
  }
  const MapInfo& info() const override { return *db_; }
  int size() const override { return static_cast<int>(db_->tiles.size()); }
  std::shared_ptr<const MapTile> tile(int id) const override {
    if (id < 0 || id >= size()) throw Error("map: no tile " + std::to_string(id) + " (the map has " + std::to_string(size()) + ")");
    return std::shared_ptr<const MapTile>(db_, &db_->tiles[id]);  // shares the database's ownership
  }
  std::vector<int> tiles_near(const Eigen::Vector2d& utm, double radius_m) const override {
    return db_->tiles_near(utm, radius_m);
  }
  bool has_images() const override { return images_; }
  cv::Mat tile_image(int id) const override { return tile(id)->image; }

 private:
  std::shared_ptr<const MapDatabase> db_;
  bool images_ = false;
};

}  // namespace

std::shared_ptr<const TileMap> in_memory_map(std::shared_ptr<const MapDatabase> db) {
  return std::make_shared<const InMemoryMap>(std::move(db));
}

}  // namespace skyfix
