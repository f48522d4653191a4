// The image tagger of a georefd built without it (GEOREF_DAEMON_IMAGES=OFF: the on-board cross
// build without exiv2 and PROJ for the target): a configuration with [images] is refused at start
// with one line, never silently ignored.
#include "georef/firmware/image_tagger.hpp"

namespace georef::firmware {

struct ImageTagger::Impl {};

bool image_tagging_available() {
  return false;
}

ImageTagger::ImageTagger() : impl_(std::make_unique<Impl>()) {}
ImageTagger::~ImageTagger() = default;

bool ImageTagger::start(const ImagesConfig&, const ImageTaggerContext&, std::string& error) {
  error =
      "[images]: this georefd was built without image tagging (GEOREF_DAEMON_IMAGES=OFF; it needs "
      "exiv2 and PROJ)";
  return false;
}
void ImageTagger::offer(const core::EoRecord&) {}
void ImageTagger::stop(double) {}
bool ImageTagger::running() const {
  return false;
}
ImageTaggerCounts ImageTagger::counts() const {
  return {};
}

}  // namespace georef::firmware
