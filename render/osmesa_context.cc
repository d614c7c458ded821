#include "render/osmesa_context.h"

#include <GL/osmesa.h>

#include <cstdlib>
#include <vector>

#include "core/error.h"
#include "render/gl_functions.h"

namespace offsite {

struct OsmesaContext::Impl {
  OSMesaContext context = nullptr;
  std::vector<unsigned char> buffer = std::vector<unsigned char>(4 * 4, 0);  // 1x1 RGBA (padded)
};

namespace {

const char* GlErrorName(GLenum e) {
  switch (e) {
    case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
    default: return "unknown GL error";
  }
}

}  // namespace

OsmesaContext::OsmesaContext() : impl_(std::make_unique<Impl>()), gl_(std::make_unique<GlFunctions>()) {
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         0,
                         OSMESA_STENCIL_BITS,
                         0,
                         OSMESA_ACCUM_BITS,
                         0,
                         OSMESA_PROFILE,
                         OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION,
                         4,
                         OSMESA_CONTEXT_MINOR_VERSION,
                         5,
                         0};
  impl_->context = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!impl_->context) {
    throw Error(
        "cannot create an OSMesa OpenGL 4.5 core-profile context (is libosmesa6 with "
        "llvmpipe installed? GALLIUM_DRIVER must be llvmpipe or unset)");
  }
  MakeCurrent();
#define OFFSITE_GL_LOAD(ret, name, args)                                                     \
  gl_->name = reinterpret_cast<decltype(gl_->name)>(OSMesaGetProcAddress("gl" #name));      \
  if (!gl_->name) {                                                                          \
    OSMesaDestroyContext(impl_->context);                                                    \
    impl_->context = nullptr;                                                                \
    throw Error("OSMesa context lacks the OpenGL function gl" #name);                        \
  }
  OFFSITE_GL_FUNCTIONS(OFFSITE_GL_LOAD)
#undef OFFSITE_GL_LOAD
  const auto str = [&](GLenum name) {
    const GLubyte* s = gl_->GetString(name);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string();
  };
  renderer_ = str(GL_RENDERER);
  version_ = str(GL_VERSION);
  GLint major = 0, minor = 0;
  gl_->GetIntegerv(GL_MAJOR_VERSION, &major);
  gl_->GetIntegerv(GL_MINOR_VERSION, &minor);
  if (major * 10 + minor < 45) {
    OSMesaDestroyContext(impl_->context);
    impl_->context = nullptr;
    throw Error("OSMesa gave OpenGL " + version_ + " but the renderer needs 4.5 core");
  }
  GLint v = 0;
  gl_->GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &v);
  max_renderbuffer_px_ = v;
  GLint f = 0;
  gl_->GetIntegerv(GL_MAX_FRAMEBUFFER_WIDTH, &f);
  if (f > 0 && f < max_renderbuffer_px_) max_renderbuffer_px_ = f;
  gl_->GetIntegerv(GL_MAX_FRAMEBUFFER_HEIGHT, &f);
  if (f > 0 && f < max_renderbuffer_px_) max_renderbuffer_px_ = f;
  gl_->GetIntegerv(GL_MAX_SAMPLES, &v);
  max_samples_ = v;
  CheckError("context creation");
}

OsmesaContext::~OsmesaContext() {
  if (impl_ && impl_->context) OSMesaDestroyContext(impl_->context);
}

void OsmesaContext::MakeCurrent() {
  if (!OSMesaMakeCurrent(impl_->context, impl_->buffer.data(), GL_UNSIGNED_BYTE, 1, 1))
    throw Error("OSMesaMakeCurrent failed");
}

void OsmesaContext::CheckError(const char* what) const {
  const GLenum e = gl_->GetError();
  if (e != GL_NO_ERROR) throw Error(fmt::format("OpenGL error {} in {}", GlErrorName(e), what));
}

}  // namespace offsite
