// Records of several streams (a dataset's tables, a log's topics), each in its own time order,
// merged into one timeline that a source emits one timestamp at a time.
//
//   MergedRecords m;
//   m.add({t, stream, index});   // per record
//   m.sort();                    // by time; at equal times by stream, in the order added
//   while (m.next([&](const Record& r) { emit(r); })) {}   // one timestamp per call
#pragma once

#include <algorithm>
#include <cstddef>
#include <tuple>
#include <vector>

#include "skyfix/core/base/time.h"

namespace skyfix {

class MergedRecords {
 public:
  struct Record {
    Timestamp t;
    int stream;         // which table or topic
    std::size_t index;  // its row or sample
  };
  void add(const Record& r) { records_.push_back(r); }
  void sort() {
    std::stable_sort(records_.begin(), records_.end(),
                     [](const Record& a, const Record& b) { return std::tie(a.t, a.stream) < std::tie(b.t, b.stream); });
  }
  // Calls `each` for every record of the next timestamp; false when none is left after them
  // (and at once when none was left).
  template <class F>
  bool next(F&& each) {
    if (next_ >= records_.size()) return false;
    const Timestamp t = records_[next_].t;
    while (next_ < records_.size() && records_[next_].t == t) each(records_[next_++]);
    return next_ < records_.size();
  }

 private:
  std::vector<Record> records_;
  std::size_t next_ = 0;
};

}  // namespace skyfix
