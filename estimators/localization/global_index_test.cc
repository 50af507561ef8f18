// The global index: word lists, the vocabulary tree, the inverted file's cosine, and ranking
// the tiles of a rendered world for frames cut from it.
#include <gtest/gtest.h>

#include <map>
#include <random>
#include <set>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/estimators/features/extractor.h"
#include "skyfix/estimators/localization/global_index.h"
#include "skyfix/estimators/localization/map_database.h"
#include "skyfix/sensors/sim/query_frames.h"
#include "skyfix/test/kit/worlds.h"

namespace skyfix {
namespace {

TEST(GlobalIndex, WordListsRoundTripAsDeltaVarintsAndRefuseGarbage) {
  const std::vector<std::uint32_t> w{0, 1, 127, 128, 300, 65535, 1u << 20, (1u << 24) - 1};
  const std::string bytes = encode_words(w);
  EXPECT_EQ(decode_words(bytes), w);
  EXPECT_LT(bytes.size(), 4 * w.size());
  EXPECT_TRUE(decode_words("").empty());
  EXPECT_THROW(decode_words(std::string(1, '\x80')), Error);           // ends inside a number
  EXPECT_THROW(decode_words(std::string("\x05\x00", 2)), Error);       // a word twice
}

TEST(GlobalIndex, SpreadSampleIsEvenAndTakesAllWhenAskedForMore) {
  EXPECT_EQ(spread_sample(5, 10), (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(spread_sample(100, 4), (std::vector<int>{12, 37, 62, 87}));
  EXPECT_TRUE(spread_sample(0, 3).empty());
}

// The score is the cosine of idf-weighted binary word vectors, idf = ln(N / N_w): checked
// against the sum written out for three tiles.
TEST(GlobalIndex, RankIsTheCosineOfIdfWeightedWordSets) {
  InvertedIndex index(10);
  index.add(0, {1, 2, 3});
  index.add(1, {2, 3, 4, 5});
  index.add(2, {7});
  EXPECT_THROW(index.add(5, {1}), Error);  // ids in order
  index.finish();
  const double n = 3;
  auto idf = [&](double tiles_with) { return std::log(n / tiles_with); };
  const std::map<int, double> w{{1, idf(1)}, {2, idf(2)}, {3, idf(2)}, {4, idf(1)}, {5, idf(1)}, {7, idf(1)}};
  auto norm = [&](std::vector<int> s) {
    double q = 0;
    for (int x : s) q += w.at(x) * w.at(x);
    return std::sqrt(q);
  };
  const std::vector<std::uint32_t> query{2, 4, 9};  // word 9: in no tile, counts for nothing
  const auto r = index.rank(query, 5);
  ASSERT_EQ(r.size(), 2u);  // tile 2 shares no word
  const double q = norm({2, 4});
  EXPECT_EQ(r[0].first, 1);
  EXPECT_NEAR(r[0].second, (w.at(2) * w.at(2) + w.at(4) * w.at(4)) / (q * norm({2, 3, 4, 5})), 1e-6);
  EXPECT_EQ(r[1].first, 0);
  EXPECT_NEAR(r[1].second, w.at(2) * w.at(2) / (q * norm({1, 2, 3})), 1e-6);
  EXPECT_EQ(index.rank(query, 1).size(), 1u);
  EXPECT_EQ(index.entries(), 8u);
}

cv::Mat random_sift_like(int rows, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> u(0, 255);
  cv::Mat d(rows, 128, CV_32F);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < 128; ++c) d.at<float>(r, c) = static_cast<float>(u(rng) * (c % 7 == 0));
  return d;
}

TEST(GlobalIndex, TheVocabularyIsDeterministicRoundTripsAndShrinksForSmallSamples) {
  GlobalIndexOptions o;
  o.branching = 8;
  o.depth = 3;
  const cv::Mat sample = random_sift_like(3000, 1);
  const Vocabulary a = Vocabulary::train(sample, o), b = Vocabulary::train(sample, o);
  EXPECT_EQ(a.serialize(), b.serialize());
  EXPECT_EQ(a.words(), 512);
  const Vocabulary back = Vocabulary::deserialize(a.serialize());
  EXPECT_EQ(back.quantize(sample.rowRange(0, 200)), a.quantize(sample.rowRange(0, 200)));
  for (std::uint32_t w : a.quantize(sample)) EXPECT_LT(w, 512u);
  // 500 descriptors: no more words than half of them (8^2 = 64 <= 250 < 8^3).
  EXPECT_EQ(Vocabulary::train(sample.rowRange(0, 500), o).words(), 64);
  EXPECT_THROW(Vocabulary::deserialize("not a vocabulary"), Error);
  std::string cut = a.serialize();
  cut.resize(cut.size() - 4);
  EXPECT_THROW(Vocabulary::deserialize(cut), Error);
  o.branching = 1;
  EXPECT_THROW(Vocabulary::train(sample, o), Error);
}

TEST(GlobalIndex, BinaryDescriptorsAreIndexedByTheirBits) {
  FeatureOptions fo;
  fo.kind = "orb";
  fo.n_features = 800;
  const msg::Features f = FeatureExtractor(fo).extract(testing::small_world().image()(cv::Rect(0, 0, 512, 512)));
  ASSERT_EQ(f.descriptors.type(), CV_8U);
  GlobalIndexOptions o;
  o.depth = 2;
  const Vocabulary v = Vocabulary::train(f.descriptors, o);
  EXPECT_TRUE(v.binary());
  EXPECT_EQ(v.descriptor_length(), 256);
  EXPECT_GT(tile_words(v, f, 0).size(), 50u);
}

// The tiles of a rendered world: each tile ranks itself first for its own features, and frames
// cut from the world find a tile they lie on among the first six.
TEST(GlobalIndex, RanksTheTilesOfARenderedWorldForFramesCutFromIt) {
  MapBuildOptions b;
  b.tile_px = 256;
  b.features.n_features = 600;
  b.keep_images = false;
  const MapDatabase db = build_map({{"world", testing::small_world()}}, b);
  cv::Mat sample;
  std::vector<cv::Mat> rows;
  for (const auto& t : db.tiles) rows.push_back(t.features.descriptors);
  cv::vconcat(rows, sample);
  const GlobalIndexOptions o;
  GlobalIndex g{Vocabulary::train(sample, o), InvertedIndex(0), o.str()};
  g.index = InvertedIndex(g.vocabulary.words());
  for (const auto& t : db.tiles) g.index.add(t.id, tile_words(g.vocabulary, t.features, o.index_features));
  g.index.finish();
  EXPECT_LT(g.index.bytes() / double(db.tiles.size()), 1024 + (g.vocabulary.words() * 8.0) / db.tiles.size());
  int self_first = 0;
  for (const auto& t : db.tiles) self_first += g.rank(t.features, 1).at(0).first == t.id;
  EXPECT_EQ(self_first, static_cast<int>(db.tiles.size()));

  sim::QueryOptions qo;
  qo.count = 20;
  qo.size_px = 256;
  const auto queries = sim::make_queries(testing::small_world(), qo);
  FeatureOptions fo;
  fo.n_features = 1000;
  const FeatureExtractor ex(fo);
  int found = 0;
  for (const auto& q : queries) {
    const Eigen::Vector2d at(q.truth_utm.easting_m, q.truth_utm.northing_m);
    std::set<int> over;  // tiles whose central half holds the frame centre
    for (const auto& t : db.tiles) {
      const Eigen::Vector2d d = (at - t.bounds.center()).cwiseAbs(), h = t.bounds.sizes() / 4;
      if (d.x() <= h.x() && d.y() <= h.y()) over.insert(t.id);
    }
    bool hit = false;
    for (const auto& [id, score] : g.rank(ex.extract(q.image), 6)) hit = hit || over.count(id);
    found += hit;
  }
  std::printf("frames whose tile ranks in the top 6: %d of %zu\n", found, queries.size());
  EXPECT_GE(found, 18);
}

}  // namespace
}  // namespace skyfix
