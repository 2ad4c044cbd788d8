#include "harness/sim/renderer.h"

#include <GL/osmesa.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.h"
#include "harness/sim/internal/mujoco_guard.h"
#include "harness/sim/internal/raw_access.h"

namespace horti::sim {
namespace {

struct OsMesaDeleter {
  void operator()(osmesa_context* ctx) const {
    // Release the context first: Mesa frees a context's framebuffers only when it is not current.
    if (OSMesaGetCurrentContext() == ctx) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    OSMesaDestroyContext(ctx);
  }
};

struct MakeContextArgs {
  const mjModel* m;
  mjrContext* con;
};

void MakeContext(void* p) {
  auto* a = static_cast<MakeContextArgs*>(p);
  mjr_makeContext(a->m, a->con, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, a->con);
}

struct DrawArgs {
  const mjModel* m;
  mjData* d;
  mjvOption* opt;
  mjvCamera* cam;
  mjvScene* scn;
  mjrContext* con;
  mjrRect viewport;
  unsigned char* rgb;
  float* depth;
  bool segment;
};

void Draw(void* p) {
  auto* a = static_cast<DrawArgs*>(p);
  mjv_updateScene(a->m, a->d, a->opt, nullptr, a->cam, mjCAT_ALL, a->scn);
  a->scn->flags[mjRND_SEGMENT] = a->segment ? 1 : 0;
  a->scn->flags[mjRND_IDCOLOR] = a->segment ? 1 : 0;
  mjr_render(a->viewport, a->scn, a->con);
  mjr_readPixels(a->rgb, a->depth, a->viewport, a->con);
  a->scn->flags[mjRND_SEGMENT] = 0;
  a->scn->flags[mjRND_IDCOLOR] = 0;
}

struct UpdateArgs {
  const mjModel* m;
  mjData* d;
  mjvOption* opt;
  mjvCamera* cam;
  mjvScene* scn;
};

void Update(void* p) {
  auto* a = static_cast<UpdateArgs*>(p);
  mjv_updateScene(a->m, a->d, a->opt, nullptr, a->cam, mjCAT_ALL, a->scn);
}

struct SegmentPassArgs {
  mjvScene* scn;
  mjrContext* con;
  mjrRect viewport;
  unsigned char* rgb;
};

// Renders the scene's geoms as it stands (no update) in segmentation colours.
void SegmentPass(void* p) {
  auto* a = static_cast<SegmentPassArgs*>(p);
  a->scn->flags[mjRND_SEGMENT] = 1;
  a->scn->flags[mjRND_IDCOLOR] = 1;
  mjr_render(a->viewport, a->scn, a->con);
  mjr_readPixels(a->rgb, nullptr, a->viewport, a->con);
  a->scn->flags[mjRND_SEGMENT] = 0;
  a->scn->flags[mjRND_IDCOLOR] = 0;
}

// Measures the drawn pixels of a segmentation canvas (bottom row first) in image pixels.
// `r` is image pixels per canvas pixel along each axis.
Silhouette Measure(const std::vector<unsigned char>& rgb, int cw, int chh, int w, int h, double r) {
  Silhouette s;
  const double ccx = 0.5 * (cw - 1), ccy = 0.5 * (chh - 1);
  const double cx = 0.5 * (w - 1), cy = 0.5 * (h - 1);
  long full = 0, in_frame = 0;
  double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
  for (int row = 0; row < chh; ++row) {
    const unsigned char* src = rgb.data() + 3 * static_cast<size_t>(cw) * row;
    const int cv = chh - 1 - row;  // top row first
    const double v = (cv - ccy) * r + cy;
    for (int cu = 0; cu < cw; ++cu) {
      if ((src[3 * cu] | src[3 * cu + 1] | src[3 * cu + 2]) == 0) continue;
      const double u = (cu - ccx) * r + cx;
      ++full;
      if (u >= -0.5 && u < w - 0.5 && v >= -0.5 && v < h - 0.5) ++in_frame;
      x0 = std::min(x0, u);
      x1 = std::max(x1, u);
      y0 = std::min(y0, v);
      y1 = std::max(y1, v);
      if (cu == 0 || cu == cw - 1 || row == 0 || row == chh - 1) s.clipped = true;
    }
  }
  if (full == 0) return s;
  s.full_px = full * r * r;
  s.in_frame_px = in_frame * r * r;
  s.x0 = x0;
  s.y0 = y0;
  s.x1 = x1;
  s.y1 = y1;
  return s;
}

}  // namespace

struct Renderer::Impl {
  const mjModel* model = nullptr;
  std::unique_ptr<osmesa_context, OsMesaDeleter> gl;
  std::vector<unsigned char>
      window_buffer;  // OSMesa's default framebuffer; MuJoCo draws off-screen
  mjvScene scn;
  mjvOption opt;
  mjrContext con;
  mjvCamera cam;
  RenderSettings settings;
  std::vector<unsigned char> rgb_scratch;
  std::vector<float> depth_scratch;
  std::vector<int32_t> segment_to_geom;  // mjvGeom segid -> model geom id (or -1), per segment pass

  void MakeCurrent() {
    if (!OSMesaMakeCurrent(gl.get(), window_buffer.data(), GL_UNSIGNED_BYTE, 16, 16)) {
      throw InternalError("OSMesaMakeCurrent failed");
    }
  }

  int CameraOrThrow(const World& world, const std::string& name) const {
    const int id = world.CameraId(name);
    if (id < 0) {
      std::string known;
      for (int i = 0; i < model->ncam; ++i)
        known += std::string(known.empty() ? "" : ", ") + mj_id2name(model, mjOBJ_CAMERA, i);
      throw InputError("--camera", "", "unknown camera '" + name + "' (known: " + known + ")");
    }
    return id;
  }

  // Renders into the scratch buffers (bottom row first, raw depth). Returns the viewport.
  mjrRect DrawRaw(const World& world, const RenderRequest& req, bool segment, bool want_depth) {
    HORTI_CHECK(internal::RawAccess::Model(world) == model, "renderer used with a different world");
    if (req.width < 16 || req.height < 16 || req.width > con.offWidth ||
        req.height > con.offHeight) {
      throw InputError("--width/--height", "",
                       "image size must be between 16x16 and " + std::to_string(con.offWidth) +
                           "x" + std::to_string(con.offHeight) + ", got " +
                           std::to_string(req.width) + "x" + std::to_string(req.height));
    }
    cam.type = mjCAMERA_FIXED;
    cam.fixedcamid = CameraOrThrow(world, req.camera);
    MakeCurrent();
    const size_t n = static_cast<size_t>(req.width) * req.height;
    rgb_scratch.resize(3 * n);
    depth_scratch.resize(n);
    DrawArgs args{model,
                  internal::RawAccess::Data(world),
                  &opt,
                  &cam,
                  &scn,
                  &con,
                  {0, 0, req.width, req.height},
                  rgb_scratch.data(),
                  want_depth ? depth_scratch.data() : nullptr,
                  segment};
    internal::GuardedMujocoCall(Draw, &args, "rendering");
    if (segment) {
      segment_to_geom.assign(scn.ngeom, -1);
      for (int i = 0; i < scn.ngeom; ++i) {
        const mjvGeom& g = scn.geoms[i];
        if (g.segid >= 0 && g.segid < scn.ngeom && g.objtype == mjOBJ_GEOM)
          segment_to_geom[g.segid] = g.objid;
      }
    }
    return args.viewport;
  }
};

Renderer::Renderer(const World& world, RenderSettings settings) : impl_(std::make_unique<Impl>()) {
  internal::InstallMujocoHooks();
  Impl& s = *impl_;
  s.model = internal::RawAccess::Model(world);
  s.settings = settings;
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         24,
                         OSMESA_STENCIL_BITS,
                         8,
                         OSMESA_PROFILE,
                         OSMESA_COMPAT_PROFILE,
                         0};
  s.gl.reset(OSMesaCreateContextAttribs(attribs, nullptr));
  if (!s.gl) throw InternalError("OSMesa could not create an off-screen GL context");
  s.window_buffer.assign(16 * 16 * 4, 0);
  s.MakeCurrent();
  mjv_defaultScene(&s.scn);
  mjv_defaultOption(&s.opt);
  mjr_defaultContext(&s.con);
  mjv_defaultCamera(&s.cam);
  for (int i = 0; i < mjNGROUP; ++i) s.opt.sitegroup[i] = 0;
  mjv_makeScene(s.model, &s.scn, s.model->ngeom + 256);
  s.scn.flags[mjRND_SHADOW] = settings.shadows ? 1 : 0;
  s.scn.flags[mjRND_REFLECTION] = settings.reflections ? 1 : 0;
  MakeContextArgs args{s.model, &s.con};
  try {
    internal::GuardedMujocoCall(MakeContext, &args, "creating the MuJoCo render context");
  } catch (...) {
    mjv_freeScene(&s.scn);
    throw;
  }
  if (s.con.currentBuffer != mjFB_OFFSCREEN) {
    mjr_freeContext(&s.con);
    mjv_freeScene(&s.scn);
    throw InternalError("MuJoCo could not use its off-screen framebuffer on this GL context");
  }
}

Renderer::~Renderer() {
  if (!impl_) return;
  impl_->MakeCurrent();
  mjr_freeContext(&impl_->con);
  mjv_freeScene(&impl_->scn);
}

CameraIntrinsics Renderer::Intrinsics(const World& world, const std::string& camera, int width,
                                      int height) const {
  const int id = impl_->CameraOrThrow(world, camera);
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.fovy_deg = world.CameraFovyDeg(id);
  k.fy = 0.5 * height / std::tan(0.5 * k.fovy_deg * M_PI / 180.0);
  k.fx = k.fy;  // MuJoCo derives the horizontal field of view from the aspect ratio: square pixels
  k.cx = 0.5 * (width - 1);
  k.cy = 0.5 * (height - 1);
  const mjModel* m = internal::RawAccess::Model(world);
  k.znear_m = m->vis.map.znear * m->stat.extent;
  k.zfar_m = m->vis.map.zfar * m->stat.extent;
  return k;
}

Frame Renderer::Render(const World& world, const RenderRequest& req) {
  Impl& s = *impl_;
  Frame frame;
  frame.camera = req.camera;
  frame.intrinsics = Intrinsics(world, req.camera, req.width, req.height);
  frame.X_WC = world.CameraPose(world.CameraId(req.camera));
  const int w = req.width, h = req.height;
  const size_t row3 = 3 * static_cast<size_t>(w);
  if (req.rgb || req.depth) {
    s.DrawRaw(world, req, /*segment=*/false, req.depth);
    if (req.rgb) {
      frame.rgb.resize(row3 * h);
      for (int y = 0; y < h; ++y) {
        std::memcpy(frame.rgb.data() + row3 * y, s.rgb_scratch.data() + row3 * (h - 1 - y), row3);
      }
    }
    if (req.depth) {
      // Invert the perspective depth mapping of glFrustum(near, far): d in [0, 1] -> metres.
      const double n = frame.intrinsics.znear_m, f = frame.intrinsics.zfar_m;
      const double max_depth = s.settings.max_depth_m;
      frame.depth_m.resize(static_cast<size_t>(w) * h);
      for (int y = 0; y < h; ++y) {
        const float* src = s.depth_scratch.data() + static_cast<size_t>(w) * (h - 1 - y);
        float* dst = frame.depth_m.data() + static_cast<size_t>(w) * y;
        for (int x = 0; x < w; ++x) {
          const double d = src[x];
          const double z = n * f / (f - d * (f - n));
          dst[x] = d >= 1.0 || z > max_depth ? 0.0f : static_cast<float>(z);
        }
      }
    }
  }
  if (req.segmentation) {
    s.DrawRaw(world, req, /*segment=*/true, false);
    frame.geom_ids.resize(static_cast<size_t>(w) * h);
    for (int y = 0; y < h; ++y) {
      const unsigned char* src = s.rgb_scratch.data() + row3 * (h - 1 - y);
      int32_t* dst = frame.geom_ids.data() + static_cast<size_t>(w) * y;
      for (int x = 0; x < w; ++x) {
        // MuJoCo writes segid + 1 as a 24-bit colour; 0 is the background.
        const int code = src[3 * x] | (src[3 * x + 1] << 8) | (src[3 * x + 2] << 16);
        dst[x] = code > 0 && code <= static_cast<int>(s.segment_to_geom.size())
                     ? s.segment_to_geom[code - 1]
                     : -1;
      }
    }
  }
  return frame;
}

std::vector<Silhouette> Renderer::Silhouettes(const World& world, const RenderRequest& req,
                                              const std::vector<std::vector<int>>& geom_groups,
                                              double widen) {
  Impl& s = *impl_;
  if (!(widen >= 1.0) || !std::isfinite(widen)) {
    throw InputError("widen", "", "must be a finite number >= 1, got " + std::to_string(widen));
  }
  HORTI_CHECK(internal::RawAccess::Model(world) == s.model, "renderer used with a different world");
  if (req.width < 16 || req.height < 16 || req.width > s.con.offWidth ||
      req.height > s.con.offHeight) {
    throw InputError("--width/--height", "",
                     "image size must be between 16x16 and " + std::to_string(s.con.offWidth) +
                         "x" + std::to_string(s.con.offHeight) + ", got " +
                         std::to_string(req.width) + "x" + std::to_string(req.height));
  }
  int cw = static_cast<int>(std::lround(req.width * widen));
  int chh = static_cast<int>(std::lround(req.height * widen));
  if (cw > s.con.offWidth || chh > s.con.offHeight) {
    cw = req.width;
    chh = req.height;
  }
  const double r = widen * req.height / chh;
  s.cam.type = mjCAMERA_FIXED;
  s.cam.fixedcamid = s.CameraOrThrow(world, req.camera);
  s.MakeCurrent();
  UpdateArgs update{s.model, internal::RawAccess::Data(world), &s.opt, &s.cam, &s.scn};
  internal::GuardedMujocoCall(Update, &update, "rendering");
  for (mjvGLCamera& c : s.scn.camera) {
    c.frustum_center *= widen;
    c.frustum_bottom *= widen;
    c.frustum_top *= widen;
  }
  const std::vector<mjvGeom> all(s.scn.geoms, s.scn.geoms + s.scn.ngeom);
  std::vector<unsigned char> rgb(3 * static_cast<size_t>(cw) * chh);
  std::vector<Silhouette> out;
  out.reserve(geom_groups.size());
  for (const std::vector<int>& group : geom_groups) {
    int n = 0;
    for (const mjvGeom& g : all) {
      if (g.objtype != mjOBJ_GEOM || g.segid < 0) continue;
      if (std::find(group.begin(), group.end(), g.objid) == group.end()) continue;
      s.scn.geoms[n++] = g;
    }
    s.scn.ngeom = n;
    if (n == 0) {
      out.emplace_back();
      continue;
    }
    SegmentPassArgs pass{&s.scn, &s.con, {0, 0, cw, chh}, rgb.data()};
    internal::GuardedMujocoCall(SegmentPass, &pass, "rendering");
    out.push_back(Measure(rgb, cw, chh, req.width, req.height, r));
  }
  std::copy(all.begin(), all.end(), s.scn.geoms);
  s.scn.ngeom = static_cast<int>(all.size());
  return out;
}

void Renderer::RenderRawForBenchmark(const World& world, const RenderRequest& request) {
  impl_->DrawRaw(world, request, false, true);
}

void Renderer::RenderRawSegmentationForBenchmark(const World& world, const RenderRequest& request) {
  impl_->DrawRaw(world, request, true, false);
}

}  // namespace horti::sim
