// A minimal ONNX writer for the tests of the DNN nodes: the protobuf wire format by hand (no
// protobuf or onnx package needed), enough for a graph of a few standard operators with float
// and int64 initializers.
//
//   OnnxGraph g;
//   g.input("images", {1, 3, 96, 128});
//   g.node("ReduceMean", {"images"}, {"gray"}, {OnnxGraph::ints("axes", {1}), OnnxGraph::int_("keepdims", 1)});
//   g.output("out", {1, 1, 6});
//   std::ofstream(path, std::ios::binary) << g.model();       // opset 11
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace skyfix::testing {

class Protobuf {
 public:
  Protobuf& varint(int field, std::uint64_t v) {
    key(field, 0);
    put_varint(v);
    return *this;
  }
  Protobuf& bytes(int field, const std::string& b) {
    key(field, 2);
    put_varint(b.size());
    s_ += b;
    return *this;
  }
  Protobuf& message(int field, const Protobuf& m) { return bytes(field, m.s_); }
  Protobuf& fixed32(int field, float f) {
    key(field, 5);
    char c[4];
    std::memcpy(c, &f, 4);
    s_.append(c, 4);
    return *this;
  }
  const std::string& str() const { return s_; }

 private:
  void key(int field, int wire) { put_varint((static_cast<std::uint64_t>(field) << 3) | static_cast<unsigned>(wire)); }
  void put_varint(std::uint64_t v) {
    do {
      unsigned char b = v & 0x7f;
      v >>= 7;
      if (v) b |= 0x80;
      s_.push_back(static_cast<char>(b));
    } while (v);
  }
  std::string s_;
};

class OnnxGraph {
 public:
  static Protobuf int_(const std::string& name, std::int64_t v) {
    Protobuf a;
    a.bytes(1, name).varint(3, static_cast<std::uint64_t>(v)).varint(20, 2);  // INT
    return a;
  }
  static Protobuf ints(const std::string& name, const std::vector<std::int64_t>& v) {
    Protobuf a;
    a.bytes(1, name);
    for (auto x : v) a.varint(8, static_cast<std::uint64_t>(x));
    a.varint(20, 7);  // INTS
    return a;
  }

  void input(const std::string& name, const std::vector<std::int64_t>& shape) { g_.message(11, value(name, shape)); }
  void output(const std::string& name, const std::vector<std::int64_t>& shape) { g_.message(12, value(name, shape)); }
  void floats(const std::string& name, const std::vector<std::int64_t>& dims, const std::vector<float>& v) {
    Protobuf t;
    for (auto d : dims) t.varint(1, static_cast<std::uint64_t>(d));
    t.varint(2, 1);  // FLOAT
    t.bytes(8, name);
    t.bytes(9, std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float)));
    g_.message(5, t);
  }
  void int64s(const std::string& name, const std::vector<std::int64_t>& v) {
    Protobuf t;
    t.varint(1, v.size());
    t.varint(2, 7);  // INT64
    t.bytes(8, name);
    t.bytes(9, std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(std::int64_t)));
    g_.message(5, t);
  }
  void node(const std::string& op, const std::vector<std::string>& in, const std::vector<std::string>& out,
            const std::vector<Protobuf>& attributes = {}) {
    Protobuf n;
    for (const auto& i : in) n.bytes(1, i);
    for (const auto& o : out) n.bytes(2, o);
    n.bytes(3, op + "_" + std::to_string(++nodes_));
    n.bytes(4, op);
    for (const auto& a : attributes) n.message(5, a);
    g_.message(1, n);
  }
  std::string model(int opset = 11) const {
    Protobuf graph = g_;
    graph.bytes(2, "skyfix_test");
    Protobuf ops;
    ops.bytes(1, "").varint(2, static_cast<std::uint64_t>(opset));
    Protobuf m;
    m.varint(1, 6).bytes(2, "skyfix test kit").message(7, graph).message(8, ops);
    return m.str();
  }

 private:
  static Protobuf value(const std::string& name, const std::vector<std::int64_t>& shape) {
    Protobuf dims;
    for (auto d : shape) {
      Protobuf dim;
      dim.varint(1, static_cast<std::uint64_t>(d));
      dims.message(1, dim);
    }
    Protobuf tensor;
    tensor.varint(1, 1).message(2, dims);  // float
    Protobuf type;
    type.message(1, tensor);
    Protobuf v;
    v.bytes(1, name).message(2, type);
    return v;
  }
  Protobuf g_;
  int nodes_ = 0;
};

// A test network. Input [1, 3, kH, kW] in [0, 1]; output [1, 1, 6]: the centroid of max(0, level - gray)
// (continuous coordinates), a box of box_px, objectness 0.9 and one class score 1. Reshaped to
// [1, 6, 1] the same six values are a yolov8 column: the box and two class scores 0.9 and 1.
inline std::string dark_blob_onnx(int kW, int kH, float level, float box_px,
                                  const std::vector<std::int64_t>& shape = {1, 1, 6}) {
  OnnxGraph g;
  g.input("images", {1, 3, kH, kW});
  std::vector<float> gx(kW * kH), gy(kW * kH);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) gx[v * kW + u] = u + 0.5f, gy[v * kW + u] = v + 0.5f;  // continuous
  g.floats("minus_one", {1}, {-1.f});
  g.floats("level", {1}, {level});
  g.floats("grid_x", {1, 1, kH, kW}, gx);
  g.floats("grid_y", {1, 1, kH, kW}, gy);
  g.floats("rest", {1, 1, 1, 4}, {box_px, box_px, 0.9f, 1.f});
  g.int64s("shape", shape);
  using G = OnnxGraph;
  g.node("ReduceMean", {"images"}, {"gray"}, {G::ints("axes", {1}), G::int_("keepdims", 1)});
  g.node("Mul", {"gray", "minus_one"}, {"neg"});
  g.node("Add", {"neg", "level"}, {"below"});
  g.node("Relu", {"below"}, {"w"});
  g.node("Mul", {"w", "grid_x"}, {"wx"});
  g.node("Mul", {"w", "grid_y"}, {"wy"});
  for (const char* n : {"w", "wx", "wy"})
    g.node("ReduceSum", {n}, {std::string("s") + n}, {G::ints("axes", {2, 3}), G::int_("keepdims", 1)});
  g.node("Div", {"swx", "sw"}, {"cx"});
  g.node("Div", {"swy", "sw"}, {"cy"});
  g.node("Concat", {"cx", "cy", "rest"}, {"row"}, {G::int_("axis", 3)});
  g.node("Reshape", {"row", "shape"}, {"output"});
  g.output("output", shape);
  return g.model();
}

}  // namespace skyfix::testing
