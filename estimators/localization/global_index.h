// A compact global index of a map's tiles: what ranks the tiles of a map too large to search
// descriptor by descriptor (the kidnapped case; docs/maps.md).
//
// A bag of visual words (Sivic & Zisserman 2003) over a vocabulary tree (Nistér & Stewénius
// 2006, "Scalable recognition with a vocabulary tree"): hierarchical k-means with `branching`
// children per node and `depth` levels, trained at build time on descriptors of tiles spread
// over the map, and stored with it. A local descriptor's word is the leaf reached by taking the
// nearest child at every level. Each tile is indexed by the distinct words of its
// `index_features` strongest features; the inverted file keeps, per word, the ids of the tiles
// that have it, as delta-coded varints (about a byte a tile a word). A frame's tiles are ranked
// by the cosine of idf-weighted binary word vectors (Nistér & Stewénius section 4, with
// idf_w = ln(N / N_w) and the L2 norm):
//   score(frame, tile) = sum over words w in both of idf_w^2 / (|frame| |tile|).
//
//   Vocabulary v = Vocabulary::train(sample, o);                // sample: descriptor rows of some tiles
//   InvertedIndex index(v.words());
//   for (tile ...) index.add(tile.id, tile_words(v, tile.features, o.index_features));  // ids ascending
//   index.finish();
//   GlobalIndex g{v, std::move(index), o.str()};
//   auto best = g.rank(frame.descriptors, 20);                 // (tile id, cosine), best first
//
// Descriptors: float rows (SIFT, RootSIFT) as they are, binary rows (CV_8U: ORB, AKAZE) as
// their bits; each row is L2-normalised before it is assigned.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "skyfix/core/msg/vision.h"

namespace skyfix {

struct GlobalIndexOptions {
  int branching = 16;              // children per node of the vocabulary tree
  int depth = 4;                   // levels: branching^depth words (fewer for a small map: at most
                                   // half as many words as training descriptors)
  int index_features = 600;        // a tile's strongest features (by response) that index it
  int train_tiles = 2000;          // tiles the vocabulary is trained on (spread over the map)
  int train_descriptors = 200000;  // descriptors it is trained on
  // The settings as text, for a database's meta (what `db merge` compares).
  std::string str() const;
  // Every problem with these settings, "" when none.
  std::string validate() const;
};

class Vocabulary {
 public:
  Vocabulary() = default;
  // Hierarchical k-means over `sample` (descriptor rows); deterministic for the same sample.
  static Vocabulary train(const cv::Mat& sample, const GlobalIndexOptions& o);

  int words() const { return leaves_; }
  bool empty() const { return centres_.empty(); }
  bool binary() const { return binary_; }
  int descriptor_length() const { return centres_.cols; }  // in floats (bits for binary descriptors)
  // The word of each descriptor row.
  std::vector<std::uint32_t> quantize(const cv::Mat& descriptors) const;
  std::size_t bytes() const { return centres_.total() * sizeof(float); }

  // A byte string of the tree, and back. Throws Error on bytes that are not one.
  std::string serialize() const;
  static Vocabulary deserialize(const std::string& bytes);

 private:
  cv::Mat unit_rows(const cv::Mat& descriptors) const;
  int branching_ = 0, depth_ = 0, leaves_ = 0;
  bool binary_ = false;
  // Every node but the root, level by level (branching, then branching^2, ...): children of
  // node i of a level are rows branching * i .. branching * i + branching - 1 of the next.
  cv::Mat centres_;
};

// The words that index a tile (or a frame): those of its `n` strongest features by keypoint
// response (n <= 0: all), sorted and distinct.
std::vector<std::uint32_t> tile_words(const Vocabulary& v, const msg::Features& f, int n);

// Sorted distinct words as delta-coded varints, and back (Error on bytes that are not).
std::string encode_words(const std::vector<std::uint32_t>& words);
std::vector<std::uint32_t> decode_words(const std::string& bytes);

class InvertedIndex {
 public:
  explicit InvertedIndex(int words = 0);
  // Tile `tile`'s words (sorted, distinct); tiles in increasing id order, ids 0, 1, ...
  void add(int tile, const std::vector<std::uint32_t>& words);
  // The idf of every word and the norm of every tile: after the last add, before rank.
  void finish();
  int tiles() const { return static_cast<int>(norm_.size()); }
  std::size_t entries() const { return entries_; }
  std::size_t bytes() const;  // the lists, the tiles' norms and the words' idf
  // The `k` best tiles by cosine with `words` (sorted, distinct), best first; tiles that share
  // no word are not listed.
  std::vector<std::pair<int, double>> rank(const std::vector<std::uint32_t>& words, int k) const;

 private:
  template <class F>
  void each_tile(std::uint32_t word, F&& f) const;  // f(tile id) for every tile that has the word
  std::vector<std::string> lists_;     // per word: delta varints of tile ids
  std::vector<std::uint32_t> last_;    // per word: the last tile id added
  std::vector<std::uint32_t> count_;   // per word: tiles that have it
  std::vector<float> idf_, norm_;
  std::size_t entries_ = 0;
};

struct GlobalIndex {
  Vocabulary vocabulary;
  InvertedIndex index;
  std::string settings;  // GlobalIndexOptions::str() of the build
  std::vector<std::pair<int, double>> rank(const msg::Features& frame, int k) const {
    return index.rank(tile_words(vocabulary, frame, 0), k);
  }
};

// The ids of `k` of `n` items spread evenly over 0..n-1 (all of them when k >= n): the tiles a
// global index is trained on, the same for every build of the same map.
std::vector<int> spread_sample(int n, int k);

}  // namespace skyfix
