// The OpenGL 4.5 core functions the renderer uses, as a table of pointers loaded through
// OSMesaGetProcAddress (libOSMesa does not export every entry point, e.g. glClipControl).
// Internal to render/: only render/*.cc include this header.
#pragma once

#include <GL/glcorearb.h>

namespace offsite {

// X(return type, name without "gl", parameter list)
#define OFFSITE_GL_FUNCTIONS(X)                                                           \
  X(GLenum, GetError, (void))                                                              \
  X(const GLubyte*, GetString, (GLenum name))                                              \
  X(void, GetIntegerv, (GLenum pname, GLint * data))                                       \
  X(void, Viewport, (GLint x, GLint y, GLsizei width, GLsizei height))                     \
  X(void, ClearBufferfv, (GLenum buffer, GLint drawbuffer, const GLfloat* value))          \
  X(void, Enable, (GLenum cap))                                                            \
  X(void, Disable, (GLenum cap))                                                           \
  X(void, DepthFunc, (GLenum func))                                                        \
  X(void, DepthMask, (GLboolean flag))                                                     \
  X(void, ColorMask, (GLboolean red, GLboolean green, GLboolean blue, GLboolean alpha))    \
  X(void, ClipControl, (GLenum origin, GLenum depth))                                      \
  X(void, PolygonOffset, (GLfloat factor, GLfloat units))                                  \
  X(void, BlendFunc, (GLenum sfactor, GLenum dfactor))                                     \
  X(void, Finish, (void))                                                                  \
  X(void, PixelStorei, (GLenum pname, GLint param))                                        \
  X(void, ReadPixels, (GLint x, GLint y, GLsizei width, GLsizei height, GLenum format,     \
                       GLenum type, void* pixels))                                         \
  X(void, ReadBuffer, (GLenum src))                                                        \
  X(void, DrawBuffers, (GLsizei n, const GLenum* bufs))                                    \
  X(void, GenFramebuffers, (GLsizei n, GLuint * ids))                                      \
  X(void, DeleteFramebuffers, (GLsizei n, const GLuint* ids))                              \
  X(void, BindFramebuffer, (GLenum target, GLuint framebuffer))                            \
  X(void, FramebufferRenderbuffer, (GLenum target, GLenum attachment,                      \
                                    GLenum renderbuffertarget, GLuint renderbuffer))       \
  X(GLenum, CheckFramebufferStatus, (GLenum target))                                       \
  X(void, GenRenderbuffers, (GLsizei n, GLuint * ids))                                     \
  X(void, DeleteRenderbuffers, (GLsizei n, const GLuint* ids))                             \
  X(void, BindRenderbuffer, (GLenum target, GLuint renderbuffer))                          \
  X(void, RenderbufferStorage, (GLenum target, GLenum internalformat, GLsizei width,       \
                                GLsizei height))                                           \
  X(void, RenderbufferStorageMultisample, (GLenum target, GLsizei samples,                 \
                                           GLenum internalformat, GLsizei width,           \
                                           GLsizei height))                                \
  X(void, BlitFramebuffer, (GLint srcX0, GLint srcY0, GLint srcX1, GLint srcY1,            \
                            GLint dstX0, GLint dstY0, GLint dstX1, GLint dstY1,            \
                            GLbitfield mask, GLenum filter))                               \
  X(GLuint, CreateShader, (GLenum type))                                                   \
  X(void, ShaderSource, (GLuint shader, GLsizei count, const GLchar* const* string,        \
                         const GLint* length))                                             \
  X(void, CompileShader, (GLuint shader))                                                  \
  X(void, GetShaderiv, (GLuint shader, GLenum pname, GLint * params))                      \
  X(void, GetShaderInfoLog, (GLuint shader, GLsizei bufSize, GLsizei * length,             \
                             GLchar * infoLog))                                            \
  X(void, DeleteShader, (GLuint shader))                                                   \
  X(GLuint, CreateProgram, (void))                                                         \
  X(void, AttachShader, (GLuint program, GLuint shader))                                   \
  X(void, LinkProgram, (GLuint program))                                                   \
  X(void, GetProgramiv, (GLuint program, GLenum pname, GLint * params))                    \
  X(void, GetProgramInfoLog, (GLuint program, GLsizei bufSize, GLsizei * length,           \
                              GLchar * infoLog))                                           \
  X(void, DeleteProgram, (GLuint program))                                                 \
  X(void, UseProgram, (GLuint program))                                                    \
  X(GLint, GetUniformLocation, (GLuint program, const GLchar* name))                       \
  X(void, Uniform1i, (GLint location, GLint v0))                                           \
  X(void, Uniform1f, (GLint location, GLfloat v0))                                         \
  X(void, Uniform2f, (GLint location, GLfloat v0, GLfloat v1))                             \
  X(void, Uniform3f, (GLint location, GLfloat v0, GLfloat v1, GLfloat v2))                 \
  X(void, Uniform4f, (GLint location, GLfloat v0, GLfloat v1, GLfloat v2, GLfloat v3))     \
  X(void, UniformMatrix3fv, (GLint location, GLsizei count, GLboolean transpose,           \
                             const GLfloat* value))                                        \
  X(void, UniformMatrix4fv, (GLint location, GLsizei count, GLboolean transpose,           \
                             const GLfloat* value))                                        \
  X(void, GenVertexArrays, (GLsizei n, GLuint * arrays))                                   \
  X(void, DeleteVertexArrays, (GLsizei n, const GLuint* arrays))                           \
  X(void, BindVertexArray, (GLuint array))                                                 \
  X(void, GenBuffers, (GLsizei n, GLuint * buffers))                                       \
  X(void, DeleteBuffers, (GLsizei n, const GLuint* buffers))                               \
  X(void, BindBuffer, (GLenum target, GLuint buffer))                                      \
  X(void, BufferData, (GLenum target, GLsizeiptr size, const void* data, GLenum usage))    \
  X(void, VertexAttribPointer, (GLuint index, GLint size, GLenum type,                     \
                                GLboolean normalized, GLsizei stride,                      \
                                const void* pointer))                                      \
  X(void, VertexAttribIPointer, (GLuint index, GLint size, GLenum type, GLsizei stride,    \
                                 const void* pointer))                                     \
  X(void, EnableVertexAttribArray, (GLuint index))                                         \
  X(void, DrawArrays, (GLenum mode, GLint first, GLsizei count))                           \
  X(void, GenTextures, (GLsizei n, GLuint * textures))                                     \
  X(void, DeleteTextures, (GLsizei n, const GLuint* textures))                             \
  X(void, BindTexture, (GLenum target, GLuint texture))                                    \
  X(void, ActiveTexture, (GLenum texture))                                                 \
  X(void, TexImage2D, (GLenum target, GLint level, GLint internalformat, GLsizei width,    \
                       GLsizei height, GLint border, GLenum format, GLenum type,           \
                       const void* pixels))                                                \
  X(void, TexParameteri, (GLenum target, GLenum pname, GLint param))                       \
  X(void, GenerateMipmap, (GLenum target))

struct GlFunctions {
#define OFFSITE_GL_DECLARE(ret, name, args) ret(APIENTRYP name) args = nullptr;
  OFFSITE_GL_FUNCTIONS(OFFSITE_GL_DECLARE)
#undef OFFSITE_GL_DECLARE
};

}  // namespace offsite
