// CSV logs: any text is read (lenient, as sources do) or refused with an Error; every cell
// of every kept row is read as a number, as the sensor sources do.
#include "fuzz.h"
#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/io/csv.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace skyfix;
  const std::string s = fuzz::text(data, size);
  for (const char delimiter : {',', ' '}) {
    try {
      const CsvTable t = CsvTable::parse(s, "fuzz.csv", delimiter, {}, /*lenient=*/true);
      std::vector<int> all;
      for (std::size_t c = 0; c < t.header().size(); ++c) all.push_back(static_cast<int>(c));
      std::vector<double> v;
      std::string problem;
      for (std::size_t r = 0; r < t.rows(); ++r) {
        FUZZ_CHECK(t.line(static_cast<int>(r)) > 0, "a row without a line number");
        (void)t.numbers(r, all, v, problem);
        for (int c : all) {
          try {
            (void)t.integer(r, c);
          } catch (const Error&) {
          }
        }
      }
      for (const auto& b : t.bad_lines()) FUZZ_CHECK(b.line > 0, "a bad line without a line number");
    } catch (const Error&) {
    }
  }
  return 0;
}
