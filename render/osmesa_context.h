// An OSMesa (Mesa llvmpipe) offscreen OpenGL 4.5 core-profile context: no display, no X
// server. Rendering goes to framebuffer objects; the context's own buffer is 1 x 1.
#pragma once

#include <memory>
#include <string>

namespace offsite {

struct GlFunctions;

class OsmesaContext {
 public:
  // Creates a core-profile context of at least GL 4.5 and makes it current on the calling
  // thread; loads the GL entry points. Throws offsite::Error saying why when no context
  // can be made (OSMesa missing, version too old, an entry point absent).
  OsmesaContext();
  ~OsmesaContext();
  OsmesaContext(const OsmesaContext&) = delete;
  OsmesaContext& operator=(const OsmesaContext&) = delete;

  // Makes this context current on the calling thread (it is after construction).
  void MakeCurrent();
  const GlFunctions& gl() const { return *gl_; }

  std::string renderer() const { return renderer_; }  // e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  std::string version() const { return version_; }    // e.g. "4.5 (Core Profile) Mesa 22.3.6"
  int max_renderbuffer_px() const { return max_renderbuffer_px_; }  // px, per side
  int max_samples() const { return max_samples_; }

  // Throws offsite::Error naming `what` if GL reports an error.
  void CheckError(const char* what) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::unique_ptr<GlFunctions> gl_;
  std::string renderer_, version_;
  int max_renderbuffer_px_ = 0;
  int max_samples_ = 0;
};

}  // namespace offsite
