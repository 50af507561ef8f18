// EXIF and XMP: any bytes give a photo's metadata (missing tags empty) or an Error.
#include "fuzz.h"
#include "skyfix/core/base/diagnostics.h"
#include "skyfix/sensors/io/photo_metadata.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace skyfix;
  try {
    const PhotoMetadata m = read_photo_metadata(data, size, "fuzz.jpg");
    if (m.lat_deg) (void)*m.lat_deg;
    try {
      (void)camera_from_exif(m.optics, 4000, 3000);
    } catch (const Error&) {
    }
  } catch (const Error&) {
  }
  return 0;
}
