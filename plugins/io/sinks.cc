// Sinks: csv_sink writes any tabular message type, null_sink discards.
#include "skyfix/core/base/log.h"
#include "skyfix/core/msg/packet.h"
#include "skyfix/plugins/io/io_nodes.h"
#include "skyfix/sensors/io/csv.h"

namespace skyfix::io {
namespace {

class CsvSink final : public Node {
 public:
  struct Options {
    std::filesystem::path path;
    bool header = true;
    int flush_every = 0;
    static void declare(Schema<Options>& s) {
      s.param("path", &Options::path).writes_file().required().doc("output file; parent directories are created");
      s.param("header", &Options::header).doc("write a header row (timestamp_ns, then the message's columns)");
      s.param("flush_every", &Options::flush_every)
          .min(0)
          .unit("rows")
          .doc("flush to disk every N rows so a crash loses at most N rows (0: at close only)");
    }
  };
  static constexpr const char* kType = "csv_sink";
  static void declare(ContractBuilder& c) {
    c.doc("writes every packet as one CSV row: timestamp_ns, then the message's columns")
        .input_any("in", InputPolicy::kAny, "packets of any type with a tabular form (see `skyfix describe --messages`)");
  }

  CsvSink(const Options& o, const NodeContext& ctx) : o_(o), name_(ctx.name) {}

  void open() override { writer_.open(o_.path); }

  void process(const InputSet& in, Outputs&) override {
    const Packet& p = in[0];
    const MessageType* t = p.type();
    if (!t->csv_row) throw Error("csv_sink cannot write " + t->name + ": that message type has no tabular form");
    if (!type_) {
      type_ = t;
      std::vector<std::string> h{"timestamp_ns"};
      t->csv_header(h);
      width_ = h.size();
      if (!t->csv_multi_row) {  // a type with cells past its columns: numbered extra columns
        row_.clear();
        t->csv_row(p.data(), row_);
        for (std::size_t k = h.size() - 1; k < row_.size(); ++k) h.push_back("v" + std::to_string(k));
      }
      if (o_.header) writer_.write(h);
    } else if (t != type_) {
      throw Error("csv_sink got " + t->name + " after " + type_->name + "; one sink writes one message type");
    }
    row_.assign(1, std::to_string(p.timestamp()));
    t->csv_row(p.data(), row_);
    if (t->csv_multi_row && width_ > 0 && row_.size() > width_) {  // k rows of width_ cells
      for (std::size_t at = 0; at + width_ <= row_.size(); at += width_)
        writer_.write(std::vector<std::string>(row_.begin() + static_cast<std::ptrdiff_t>(at),
                                               row_.begin() + static_cast<std::ptrdiff_t>(at + width_)));
    } else {
      writer_.write(row_);
    }
    if (o_.flush_every > 0 && ++rows_ % static_cast<std::uint64_t>(o_.flush_every) == 0) writer_.flush();
  }

  void close(Outputs&) override {
    if (!type_ && o_.header) writer_.write({"timestamp_ns"});
    writer_.close();
  }

 private:
  Options o_;
  std::string name_;
  CsvWriter writer_;
  const MessageType* type_ = nullptr;
  std::size_t width_ = 0;  // cells per row, the timestamp included
  std::vector<std::string> row_;
  std::uint64_t rows_ = 0;
};

class NullSink final : public Node {
 public:
  using Options = NoOptions;
  static constexpr const char* kType = "null_sink";
  static void declare(ContractBuilder& c) {
    c.doc("discards every packet (counts show in --stats)").input_any("in", InputPolicy::kAny, "anything");
  }
  NullSink(const Options&, const NodeContext&) {}
};

}  // namespace

NodeType csv_sink_type() { return make_node_type<CsvSink>(); }
NodeType null_sink_type() { return make_node_type<NullSink>(); }

}  // namespace skyfix::io
