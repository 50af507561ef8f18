#include "skyfix/estimators/ground/svr_mapper.h"

#include <opencv2/core/persistence.hpp>
#include <opencv2/ml.hpp>

#include <algorithm>
#include <numeric>
#include <random>

#include "skyfix/core/base/diagnostics.h"
#include "skyfix/core/base/strings.h"
#include "skyfix/sensors/io/csv.h"

namespace skyfix {
namespace {

cv::Ptr<cv::ml::SVM> make_svr(const SvrMapperOptions& o) {
  auto s = cv::ml::SVM::create();
  s->setType(cv::ml::SVM::EPS_SVR);
  s->setKernel(cv::ml::SVM::RBF);
  s->setC(o.C);
  s->setGamma(o.gamma);
  s->setP(o.epsilon);
  s->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER + cv::TermCriteria::EPS, 1000000, 1e-5));
  return s;
}

double rmse3(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  double s = 0;
  for (std::size_t k = 0; k < a.size(); ++k) s += (a[k] - b[k]).squaredNorm();
  return a.empty() ? NAN : std::sqrt(s / a.size());
}

template <class V>
std::vector<V> pick(const std::vector<V>& v, const std::vector<std::size_t>& idx) {
  std::vector<V> out;
  for (std::size_t i : idx) out.push_back(v[i]);
  return out;
}

}  // namespace

SvrMapper SvrMapper::train(const std::vector<Eigen::VectorXd>& X, const std::vector<Eigen::Vector3d>& Y,
                           const SvrMapperOptions& o) {
  if (X.empty() || X.size() != Y.size()) throw Error("SVR mapper: training needs as many positions as pixel sets");
  const auto n = static_cast<int>(X.size());
  const auto d = static_cast<int>(X[0].size());
  for (const auto& x : X)
    if (x.size() != d) throw Error("SVR mapper: every sample needs the same number of pixel coordinates");
  SvrMapper m;
  m.o_ = o;
  m.x_mean_ = Eigen::VectorXd::Zero(d);
  for (const auto& x : X) m.x_mean_ += x;
  m.x_mean_ /= n;
  m.x_sd_ = Eigen::VectorXd::Zero(d);
  for (const auto& x : X) m.x_sd_ += (x - m.x_mean_).cwiseAbs2();
  m.x_sd_ = (m.x_sd_ / n).cwiseSqrt().cwiseMax(1e-9);
  m.y_mean_.setZero();
  for (const auto& y : Y) m.y_mean_ += y;
  m.y_mean_ /= n;
  m.y_sd_.setZero();
  for (const auto& y : Y) m.y_sd_ += (y - m.y_mean_).cwiseAbs2();
  m.y_sd_ = (m.y_sd_ / n).cwiseSqrt().cwiseMax(1e-9);

  cv::Mat samples(n, d, CV_32F);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < d; ++j) samples.at<float>(i, j) = static_cast<float>((X[i][j] - m.x_mean_[j]) / m.x_sd_[j]);
  for (int axis = 0; axis < 3; ++axis) {
    cv::Mat target(n, 1, CV_32F);
    for (int i = 0; i < n; ++i)
      target.at<float>(i) = static_cast<float>((Y[i][axis] - m.y_mean_[axis]) / m.y_sd_[axis]);
    auto s = make_svr(o);
    s->train(cv::ml::TrainData::create(samples, cv::ml::ROW_SAMPLE, target));
    m.svr_[axis] = s;
  }
  return m;
}

Eigen::Vector3d SvrMapper::predict(const Eigen::VectorXd& x) const {
  if (x.size() != x_mean_.size()) throw Error("SVR mapper: wrong number of pixel coordinates");
  cv::Mat row(1, static_cast<int>(x.size()), CV_32F);
  for (int j = 0; j < x.size(); ++j) row.at<float>(j) = static_cast<float>((x[j] - x_mean_[j]) / x_sd_[j]);
  Eigen::Vector3d p;
  for (int axis = 0; axis < 3; ++axis) p[axis] = y_mean_[axis] + y_sd_[axis] * svr_[axis]->predict(row);
  return p;
}

void SvrMapper::save(const std::filesystem::path& file) const {
  cv::FileStorage fs(file.string(), cv::FileStorage::WRITE);
  if (!fs.isOpened()) throw Error("cannot write '" + file.string() + "'");
  auto mat = [](const Eigen::VectorXd& v) {
    cv::Mat m(1, static_cast<int>(v.size()), CV_64F);
    for (int j = 0; j < v.size(); ++j) m.at<double>(j) = v[j];
    return m;
  };
  fs << "kind"
     << "skyfix_svr_mapper"
     << "version" << 1;
  fs << "C" << o_.C << "gamma" << o_.gamma << "epsilon" << o_.epsilon;
  fs << "x_mean" << mat(x_mean_) << "x_sd" << mat(x_sd_) << "y_mean" << mat(y_mean_) << "y_sd" << mat(y_sd_);
  const char* names[] = {"svr_x", "svr_y", "svr_z"};
  for (int axis = 0; axis < 3; ++axis) {
    fs << names[axis] << "{";
    svr_[axis]->write(fs);
    fs << "}";
  }
}

SvrMapper SvrMapper::load(const std::filesystem::path& file) {
  cv::FileStorage fs;
  try {
    fs.open(file.string(), cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw Error("cannot read SVR mapper '" + file.string() + "': " + e.what());
  }
  if (!fs.isOpened()) throw Error("cannot open SVR mapper '" + file.string() + "'");
  if (static_cast<std::string>(fs["kind"]) != "skyfix_svr_mapper")
    throw Error(file.string() + ": not an SVR mapper model (written by `skyfix train-mapper`)");
  SvrMapper m;
  m.o_.C = fs["C"], m.o_.gamma = fs["gamma"], m.o_.epsilon = fs["epsilon"];
  auto vec = [&](const char* key) {
    cv::Mat v;
    fs[key] >> v;
    if (v.empty()) throw Error(file.string() + ": no " + std::string(key));
    Eigen::VectorXd e(v.total());
    for (int j = 0; j < static_cast<int>(v.total()); ++j) e[j] = v.at<double>(j);
    return e;
  };
  m.x_mean_ = vec("x_mean");
  m.x_sd_ = vec("x_sd");
  const Eigen::VectorXd ym = vec("y_mean"), ys = vec("y_sd");
  if (ym.size() != 3 || ys.size() != 3 || m.x_sd_.size() != m.x_mean_.size())
    throw Error(file.string() + ": inconsistent scaling");
  m.y_mean_ = ym, m.y_sd_ = ys;
  const char* names[] = {"svr_x", "svr_y", "svr_z"};
  for (int axis = 0; axis < 3; ++axis) {
    auto s = cv::ml::SVM::create();
    s->read(fs[names[axis]]);
    if (!s->isTrained()) throw Error(file.string() + ": no trained " + std::string(names[axis]));
    m.svr_[axis] = s;
  }
  return m;
}

MapperEvaluation evaluate_80_20(const std::vector<Eigen::VectorXd>& X, const std::vector<Eigen::Vector3d>& Y,
                                const SvrMapperOptions& o, unsigned seed, SvrMapper* model,
                                const std::function<void(const std::string&)>& progress) {
  auto say = [&](const std::string& m) {
    if (progress) progress(m);
  };
  MapperEvaluation e;
  std::vector<std::size_t> idx(X.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::mt19937 rng(seed);
  std::shuffle(idx.begin(), idx.end(), rng);
  const auto n_train = static_cast<std::size_t>(0.8 * static_cast<double>(idx.size()));
  const std::vector<std::size_t> train(idx.begin(), idx.begin() + n_train), test(idx.begin() + n_train, idx.end());
  const auto Xtr = pick(X, train);
  const auto Ytr = pick(Y, train);
  SvrMapperOptions chosen = o;
  if (o.grid_search) {
    // 5-fold cross-validation on the training set only.
    double best = INFINITY;
    int cell = 0;
    for (double C : {10.0, 100.0, 1000.0, 10000.0})
      for (double g : {0.1, 0.3, 1.0, 3.0}) {
        SvrMapperOptions t = o;
        t.C = C, t.gamma = g, t.grid_search = false;
        std::vector<Eigen::Vector3d> pred, truth;
        for (int f = 0; f < 5; ++f) {
          std::vector<std::size_t> fit, val;
          for (std::size_t k = 0; k < Xtr.size(); ++k) (static_cast<int>(k % 5) == f ? val : fit).push_back(k);
          const SvrMapper m = SvrMapper::train(pick(Xtr, fit), pick(Ytr, fit), t);
          for (std::size_t k : val) pred.push_back(m.predict(Xtr[k])), truth.push_back(Ytr[k]);
        }
        const double r = rmse3(pred, truth);
        if (r < best) best = r, chosen = t;
        say("grid " + std::to_string(++cell) + "/16: C " + format_fixed(C, 0) + ", gamma " + format_fixed(g, 1) +
            ": " + format_fixed(r * 1e3, 1) + " mm (5-fold)");
      }
  }
  say("training one SVR per axis on " + std::to_string(Xtr.size()) + " pairs");
  const SvrMapper m = SvrMapper::train(Xtr, Ytr, chosen);
  e.train = static_cast<int>(train.size());
  e.test = static_cast<int>(test.size());
  e.test_indices = test;
  e.chosen = chosen;
  Eigen::Vector3d se = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> truth;
  for (std::size_t k : test) {
    e.predictions.push_back(m.predict(X[k]));
    truth.push_back(Y[k]);
    se += (e.predictions.back() - Y[k]).cwiseAbs2();
  }
  e.rmse_m = rmse3(e.predictions, truth);
  if (!test.empty()) e.rmse_axis_m = (se / static_cast<double>(test.size())).cwiseSqrt();
  if (model) *model = m;
  return e;
}

MapperSamples read_mapper_samples(const std::filesystem::path& pixels_csv, const std::filesystem::path& mocap_csv,
                                  double max_gap_s) {
  const CsvTable px = CsvTable::read(pixels_csv), mc = CsvTable::read(mocap_csv);
  // A time column in seconds, or csv_sink's timestamp_ns; returns the column and its scale.
  auto time_column = [](const CsvTable& t) {
    const int c = t.column_of_any({"time_s", "t", "timestamp_s", "time"});
    if (c >= 0) return std::make_pair(c, 1.0);
    const int ns = t.column_of_any({"timestamp_ns"});
    if (ns >= 0) return std::make_pair(ns, 1e-9);
    throw Error(t.name() + ": no time column (time_s, t, timestamp_s, time or timestamp_ns); it has " +
                join(t.header(), ", "));
  };
  MapperSamples out;
  const auto [tp, tp_scale] = time_column(px);
  const auto [tm, tm_scale] = time_column(mc);
  std::vector<int> cols;
  for (std::size_t c = 0; c + 1 < px.header().size(); ++c) {
    const std::string a = to_lower(trim(px.header()[c])), b = to_lower(trim(px.header()[c + 1]));
    if (a.size() > 2 && a.substr(a.size() - 2) == "_x" && b == a.substr(0, a.size() - 2) + "_y") {
      out.cameras.push_back(a.substr(0, a.size() - 2));
      cols.push_back(static_cast<int>(c));
      cols.push_back(static_cast<int>(c + 1));
    }
  }
  // A camera with no pixel in any row is not in the log (csv_sink of a PixelSet writes four
  // cameras' columns, empty for those the sets do not have).
  for (std::size_t k = 0; k < out.cameras.size();) {
    bool any = false;
    for (std::size_t r = 0; r < px.rows() && !any; ++r) any = px.number(r, cols[2 * k]).has_value();
    if (any) {
      ++k;
    } else {
      out.cameras.erase(out.cameras.begin() + static_cast<long>(k));
      cols.erase(cols.begin() + static_cast<long>(2 * k), cols.begin() + static_cast<long>(2 * k + 2));
    }
  }
  if (cols.empty())
    throw Error(px.name() + ": no pixel columns: each camera needs a NAME_x, NAME_y pair (cam0_x, cam0_y) with "
                "pixels; it has " + join(px.header(), ", "));
  int xyz[3];
  const char* axes[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    xyz[k] = mc.column_of_any({axes[k], std::string(axes[k]) + "_m"});
    if (xyz[k] < 0)
      throw Error(mc.name() + ": no '" + axes[k] + "' (or " + axes[k] + "_m) column; it has " +
                  join(mc.header(), ", "));
  }
  std::vector<double> mt;
  std::vector<Eigen::Vector3d> mp;
  for (std::size_t r = 0; r < mc.rows(); ++r) {
    auto t = mc.number(r, tm);
    if (t) *t *= tm_scale;
    Eigen::Vector3d p;
    bool ok = t && std::isfinite(*t);
    for (int k = 0; k < 3 && ok; ++k) {
      const auto v = mc.number(r, xyz[k]);
      ok = v && std::isfinite(*v);
      if (ok) p[k] = *v;
    }
    if (!ok) continue;
    if (!mt.empty() && *t <= mt.back())
      throw Error(mc.name() + ":" + std::to_string(mc.line(r)) + ": time goes backwards");
    mt.push_back(*t);
    mp.push_back(p);
  }
  for (std::size_t r = 0; r < px.rows(); ++r) {
    auto t = px.number(r, tp);
    if (t) *t *= tp_scale;
    Eigen::VectorXd x(static_cast<int>(cols.size()));
    bool ok = t && std::isfinite(*t);
    for (std::size_t k = 0; k < cols.size() && ok; ++k) {
      const auto v = px.number(r, cols[k]);
      ok = v && std::isfinite(*v);
      if (ok) x[static_cast<int>(k)] = *v;
    }
    if (!ok) {
      ++out.skipped_pixels;
      continue;
    }
    const auto it = std::lower_bound(mt.begin(), mt.end(), *t);
    if (it == mt.end() || it == mt.begin() ? (it == mt.end() || *it != *t) : (*it - *(it - 1) > max_gap_s)) {
      ++out.skipped_mocap;
      continue;
    }
    const auto k = static_cast<std::size_t>(it - mt.begin());
    Eigen::Vector3d p = mp[k];
    if (*it != *t) {
      const double w = (*t - mt[k - 1]) / (mt[k] - mt[k - 1]);
      p = (1 - w) * mp[k - 1] + w * mp[k];
    }
    out.times_s.push_back(*t);
    out.pixels.push_back(x);
    out.positions.push_back(p);
  }
  return out;
}

}  // namespace skyfix
