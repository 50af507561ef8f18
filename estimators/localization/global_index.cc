#include "skyfix/estimators/localization/global_index.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <sstream>

#include "skyfix/core/base/diagnostics.h"

namespace skyfix {

std::string GlobalIndexOptions::str() const {
  std::ostringstream s;
  s << "bow branching=" << branching << " depth=" << depth << " index_features=" << index_features
    << " train_tiles=" << train_tiles << " train_descriptors=" << train_descriptors;
  return s.str();
}

std::string GlobalIndexOptions::validate() const {
  std::string why;
  if (branching < 2 || branching > 256) why += "branching must be in [2, 256]; ";
  if (depth < 1 || depth > 8) why += "depth must be in [1, 8]; ";
  if (branching >= 2 && depth >= 1 && std::pow(double(branching), depth) > (1 << 24))
    why += "branching^depth must be at most 2^24 words; ";
  if (train_tiles < 1) why += "train_tiles must be at least 1; ";
  if (train_descriptors < branching) why += "train_descriptors must be at least branching; ";
  return why;
}

std::vector<int> spread_sample(int n, int k) {
  std::vector<int> out;
  if (n <= 0 || k <= 0) return out;
  if (k >= n) {
    out.resize(n);
    std::iota(out.begin(), out.end(), 0);
    return out;
  }
  for (int j = 0; j < k; ++j) out.push_back(static_cast<int>((static_cast<long long>(j) * n + n / 2) / k));
  return out;
}

cv::Mat Vocabulary::unit_rows(const cv::Mat& d) const {
  cv::Mat f;
  if (d.type() == CV_8U && binary_) {
    f.create(d.rows, d.cols * 8, CV_32F);
    for (int r = 0; r < d.rows; ++r) {
      const unsigned char* p = d.ptr<unsigned char>(r);
      float* o = f.ptr<float>(r);
      for (int c = 0; c < d.cols; ++c)
        for (int b = 0; b < 8; ++b) o[c * 8 + b] = (p[c] >> (7 - b)) & 1 ? 1.f : 0.f;
    }
  } else {
    d.convertTo(f, CV_32F);
  }
  for (int r = 0; r < f.rows; ++r) {
    cv::Mat row = f.row(r);
    const double n = cv::norm(row);
    if (n > 0) row *= 1.0 / n;
  }
  return f;
}

Vocabulary Vocabulary::train(const cv::Mat& sample, const GlobalIndexOptions& o) {
  if (const std::string why = o.validate(); !why.empty()) throw Error("global index: " + why);
  if (sample.rows < o.branching)
    throw Error("global index: " + std::to_string(sample.rows) + " descriptors to train a vocabulary of " +
                std::to_string(o.branching) + " branches on; the map has too few features");
  Vocabulary v;
  v.binary_ = sample.type() == CV_8U;
  v.branching_ = o.branching;
  // No more words than half the training descriptors: a small map's tree is shallower (its
  // leaves would be empty, and its file and memory larger than the map's own features).
  v.depth_ = 1;
  while (v.depth_ < o.depth && std::pow(double(o.branching), v.depth_ + 1) <= sample.rows / 2.0) ++v.depth_;
  const cv::Mat x = v.unit_rows(sample);
  const int b = o.branching;
  int nodes = 0, width = 1;
  for (int l = 0; l < v.depth_; ++l) nodes += (width *= b);
  v.leaves_ = width;
  v.centres_ = cv::Mat::zeros(nodes, x.cols, CV_32F);
  // The points under each node of the current level (the root: all of them), and its centre.
  std::vector<std::vector<int>> members(1);
  members[0].resize(x.rows);
  std::iota(members[0].begin(), members[0].end(), 0);
  std::vector<cv::Mat> centre_of(1, cv::Mat::zeros(1, x.cols, CV_32F));
  cv::reduce(x, centre_of[0], 0, cv::REDUCE_AVG);
  int level_start = 0;
  // cv::kmeans draws its seeds from the thread's RNG: fixed here, so the same sample trains
  // the same tree.
  cv::RNG& rng = cv::theRNG();
  const cv::RNG saved = rng;
  for (int l = 0; l < v.depth_; ++l) {
    std::vector<std::vector<int>> next(members.size() * b);
    std::vector<cv::Mat> next_centre(members.size() * b);
    for (std::size_t n = 0; n < members.size(); ++n) {
      const std::vector<int>& m = members[n];
      const int first = static_cast<int>(n) * b;
      if (static_cast<int>(m.size()) >= b) {
        cv::Mat pts(static_cast<int>(m.size()), x.cols, CV_32F);
        for (std::size_t i = 0; i < m.size(); ++i) x.row(m[i]).copyTo(pts.row(static_cast<int>(i)));
        cv::Mat labels, centres;
        rng.state = 0x5eed5eedULL + 7919ULL * (level_start + first);
        cv::kmeans(pts, b, labels, cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 1e-4), 1,
                   cv::KMEANS_PP_CENTERS, centres);
        for (int c = 0; c < b; ++c) next_centre[first + c] = centres.row(c).clone();
        for (std::size_t i = 0; i < m.size(); ++i) next[first + labels.at<int>(static_cast<int>(i))].push_back(m[i]);
      } else {
        // Fewer points than branches: each point a child, the rest at the node's own centre
        // (never nearer than the point children to the points, so they stay empty).
        for (int c = 0; c < b; ++c) {
          if (c < static_cast<int>(m.size())) {
            next_centre[first + c] = x.row(m[c]).clone();
            next[first + c].push_back(m[c]);
          } else {
            next_centre[first + c] = centre_of[n].clone();
          }
        }
      }
    }
    for (std::size_t c = 0; c < next_centre.size(); ++c) next_centre[c].copyTo(v.centres_.row(level_start + static_cast<int>(c)));
    level_start += static_cast<int>(next_centre.size());
    members = std::move(next);
    centre_of = std::move(next_centre);
  }
  rng = saved;
  return v;
}

std::vector<std::uint32_t> Vocabulary::quantize(const cv::Mat& descriptors) const {
  std::vector<std::uint32_t> out;
  if (descriptors.empty() || empty()) return out;
  const cv::Mat x = unit_rows(descriptors);
  if (x.cols != centres_.cols)
    throw Error("global index: descriptors of " + std::to_string(x.cols) + " values, the vocabulary's have " +
                std::to_string(centres_.cols));
  out.resize(x.rows);
  const int D = x.cols, b = branching_;
  for (int r = 0; r < x.rows; ++r) {
    const float* p = x.ptr<float>(r);
    int node = 0, level_start = 0, width = b;
    for (int l = 0; l < depth_; ++l) {
      int best = 0;
      float best_d = INFINITY;
      for (int c = 0; c < b; ++c) {
        const float* q = centres_.ptr<float>(level_start + node * b + c);
        float d = 0;
        for (int j = 0; j < D; ++j) {
          const float e = p[j] - q[j];
          d += e * e;
        }
        if (d < best_d) best_d = d, best = c;
      }
      node = node * b + best;
      level_start += width;
      width *= b;
    }
    out[r] = static_cast<std::uint32_t>(node);
  }
  return out;
}

std::vector<std::uint32_t> tile_words(const Vocabulary& v, const msg::Features& f, int n) {
  cv::Mat d = f.descriptors;
  if (n > 0 && d.rows > n && static_cast<int>(f.keypoints.size()) == d.rows) {
    std::vector<int> order(d.rows);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return f.keypoints[a].response > f.keypoints[b].response; });
    cv::Mat strongest(n, d.cols, d.type());
    for (int i = 0; i < n; ++i) d.row(order[i]).copyTo(strongest.row(i));
    d = strongest;
  }
  std::vector<std::uint32_t> w = v.quantize(d);
  std::sort(w.begin(), w.end());
  w.erase(std::unique(w.begin(), w.end()), w.end());
  return w;
}

namespace {

void put_varint(std::string& s, std::uint32_t v) {
  while (v >= 0x80) {
    s.push_back(static_cast<char>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  s.push_back(static_cast<char>(v));
}

bool get_varint(const std::string& s, std::size_t& at, std::uint32_t& v) {
  v = 0;
  for (int shift = 0; shift < 35; shift += 7) {
    if (at >= s.size()) return false;
    const auto c = static_cast<unsigned char>(s[at++]);
    v |= static_cast<std::uint32_t>(c & 0x7f) << shift;
    if (!(c & 0x80)) return true;
  }
  return false;
}

constexpr char kMagic[8] = {'S', 'F', 'V', 'O', 'C', 'T', '1', '\0'};

}  // namespace

std::string encode_words(const std::vector<std::uint32_t>& words) {
  std::string s;
  std::uint32_t prev = 0;
  for (std::size_t i = 0; i < words.size(); ++i) {
    put_varint(s, i == 0 ? words[i] : words[i] - prev);
    prev = words[i];
  }
  return s;
}

std::vector<std::uint32_t> decode_words(const std::string& bytes) {
  std::vector<std::uint32_t> w;
  std::size_t at = 0;
  std::uint32_t v = 0, prev = 0;
  while (at < bytes.size()) {
    if (!get_varint(bytes, at, v)) throw Error("global index: a word list that ends inside a number");
    if (!w.empty() && v == 0) throw Error("global index: a word list that is not strictly increasing");
    prev = w.empty() ? v : prev + v;
    w.push_back(prev);
  }
  return w;
}

std::string Vocabulary::serialize() const {
  std::string s(kMagic, sizeof kMagic);
  const std::int32_t h[5] = {branching_, depth_, binary_ ? 1 : 0, centres_.rows, centres_.cols};
  s.append(reinterpret_cast<const char*>(h), sizeof h);
  const cv::Mat c = centres_.isContinuous() ? centres_ : centres_.clone();
  s.append(reinterpret_cast<const char*>(c.data), c.total() * sizeof(float));
  return s;
}

Vocabulary Vocabulary::deserialize(const std::string& bytes) {
  std::int32_t h[5];
  if (bytes.size() < sizeof kMagic + sizeof h || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    throw Error("global index: not a skyfix vocabulary");
  std::memcpy(h, bytes.data() + sizeof kMagic, sizeof h);
  Vocabulary v;
  v.branching_ = h[0], v.depth_ = h[1], v.binary_ = h[2] != 0;
  GlobalIndexOptions o;
  o.branching = h[0], o.depth = h[1];
  if (!o.validate().empty()) throw Error("global index: a vocabulary of " + o.validate());
  int nodes = 0, width = 1;
  for (int l = 0; l < v.depth_; ++l) nodes += (width *= v.branching_);
  v.leaves_ = width;
  if (h[3] != nodes || h[4] < 1 || h[4] > 8192 ||
      bytes.size() != sizeof kMagic + sizeof h + std::size_t(nodes) * h[4] * sizeof(float))
    throw Error("global index: a vocabulary whose size does not match its tree");
  v.centres_.create(nodes, h[4], CV_32F);
  std::memcpy(v.centres_.data, bytes.data() + sizeof kMagic + sizeof h, v.centres_.total() * sizeof(float));
  return v;
}

template <class F>
void InvertedIndex::each_tile(std::uint32_t w, F&& f) const {
  std::size_t at = 0;
  std::uint32_t d = 0, t = 0;
  for (std::uint32_t k = 0; k < count_[w]; ++k) {
    get_varint(lists_[w], at, d);
    t = k == 0 ? d : t + d;
    f(t);
  }
}

InvertedIndex::InvertedIndex(int words) : lists_(words), last_(words, 0), count_(words, 0) {}

void InvertedIndex::add(int tile, const std::vector<std::uint32_t>& words) {
  if (tile != tiles()) throw Error("global index: tiles must be added in id order 0, 1, ...");
  if (!idf_.empty()) throw Error("global index: a tile added after finish()");
  for (std::size_t i = 0; i < words.size(); ++i) {
    const std::uint32_t w = words[i];
    if (w >= lists_.size()) throw Error("global index: word " + std::to_string(w) + " is not in the vocabulary");
    if (i > 0 && w <= words[i - 1]) throw Error("global index: a tile's words must be sorted and distinct");
    put_varint(lists_[w], count_[w] == 0 ? static_cast<std::uint32_t>(tile) : static_cast<std::uint32_t>(tile) - last_[w]);
    last_[w] = static_cast<std::uint32_t>(tile);
    ++count_[w];
    ++entries_;
  }
  norm_.push_back(0.f);  // summed in finish(), from the lists
}

void InvertedIndex::finish() {
  const double n = std::max(1, tiles());
  idf_.assign(std::max<std::size_t>(1, lists_.size()), 0.f);
  std::vector<double> norm2(norm_.size(), 0);
  for (std::size_t w = 0; w < lists_.size(); ++w) {
    if (!count_[w]) continue;
    idf_[w] = static_cast<float>(std::log(n / count_[w]));
    const double i2 = double(idf_[w]) * idf_[w];
    each_tile(static_cast<std::uint32_t>(w), [&](std::uint32_t t) { norm2[t] += i2; });
  }
  for (std::size_t t = 0; t < norm_.size(); ++t) norm_[t] = static_cast<float>(std::sqrt(norm2[t]));
  last_.clear();
  last_.shrink_to_fit();
  for (auto& l : lists_) l.shrink_to_fit();
}

std::size_t InvertedIndex::bytes() const {
  std::size_t b = (norm_.size() + idf_.size()) * sizeof(float) + count_.size() * sizeof(std::uint32_t);
  for (const auto& l : lists_) b += l.size();
  return b;
}

std::vector<std::pair<int, double>> InvertedIndex::rank(const std::vector<std::uint32_t>& words, int k) const {
  std::vector<std::pair<int, double>> out;
  if (idf_.empty() || k <= 0) return out;
  std::vector<float> score(norm_.size(), 0.f);
  double q2 = 0;
  for (std::uint32_t w : words) {
    if (w >= lists_.size() || !count_[w]) continue;
    const float i2 = idf_[w] * idf_[w];
    q2 += i2;
    each_tile(w, [&](std::uint32_t t) { score[t] += i2; });
  }
  if (q2 <= 0) return out;
  const double qn = std::sqrt(q2);
  for (std::size_t t = 0; t < score.size(); ++t)
    if (score[t] > 0 && norm_[t] > 0) out.emplace_back(static_cast<int>(t), score[t] / (qn * norm_[t]));
  const auto by_score = [](const auto& a, const auto& b) { return a.second > b.second || (a.second == b.second && a.first < b.first); };
  const std::size_t n = std::min<std::size_t>(k, out.size());
  std::partial_sort(out.begin(), out.begin() + n, out.end(), by_score);
  out.resize(n);
  return out;
}

}  // namespace skyfix
