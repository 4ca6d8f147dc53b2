/* The kernels' public declarations: kernel.c includes this file (so the compiler checks every
 * definition against it) and the build (setup.py) hands the same text to cffi, whose generated
 * module calls each function through these types (so a Python call with the wrong number or
 * kind of arguments is a TypeError). No preprocessor lines below the guard: cffi reads them. */
#ifndef LITSPHERE_KERNEL_H
#define LITSPHERE_KERNEL_H
#include <stdint.h>
typedef int64_t i64;
/* BEGIN DECLARATIONS */
void ls_raster(i64 n_work, const i64 *work, const double *tests64, const float *tests32,
               const double *corners, const double *hom, const uint8_t *small, const double *ax,
               const double *ay, const float *ax32, const float *ay32, const i64 *img_ptr,
               const i64 *img_w, const i64 *img_h, const i64 *img_opaque, int filter,
               double tol64, float tol32, float *buffer, i64 total, i64 grid_n,
               uint8_t *covered, double *scratch);
void ls_over(i64 n, const i64 *ptr, const i64 *strides, const i64 *shape);
void ls_reduce2(const float *src, i64 c0, i64 c1, i64 h, i64 w, i64 sc, i64 sr, float *dst,
                i64 dc, i64 dr, float *line);
void ls_clamp(float *q, i64 ch, i64 n, i64 s);
void ls_up2_blend(const float *x, i64 c0, i64 c1, i64 hc, i64 wc, const float *p, i64 pc, i64 pr,
                  const float *wgt, i64 wr, float *out, i64 oc, i64 orow, i64 h, i64 w,
                  float *scratch);
void ls_pull_levels(const i64 *levels, i64 ch, i64 n, const i64 *hs, const i64 *ws, float *line);
void ls_push_levels(const i64 *levels, i64 ch, i64 n, const i64 *hs, const i64 *ws, float *out,
                    float *xa, float *xb, float *scratch);
void ls_push_holes(const float *x, i64 c0, i64 c1, i64 hc, i64 wc, i64 wf, i64 n,
                   const i64 *holes, const float *w0, float *out, i64 os);
void ls_push_final(const float *x, i64 ch, i64 hc, i64 wc, const float *p, i64 pc, i64 pr,
                   const float *wgt, i64 wr, const uint8_t *where, i64 h, i64 w, float *out,
                   i64 oc, i64 orow, i64 ocol, int clip, i64 lo, i64 hi, float *scratch);
void ls_gaussian(const float *img, i64 ch, i64 h, i64 w, i64 sc, i64 sr, const float *mult,
                 i64 mr, const double *fw, i64 r, float *out, i64 oc, i64 orow,
                 const float *oscale, i64 osr, i64 lo, i64 hi, const i64 *span, double *scratch);
void ls_push_disk(const float *x, i64 ch, i64 hc, i64 wc, i64 w, const i64 *span,
                  const float *w0, float *out, i64 os, i64 lo, i64 hi);
void ls_pull_dirty(const i64 *levels, i64 ch1, i64 n, const i64 *hs, const i64 *ws,
                   const i64 *box, float *slab, float *line);
void ls_pull_scaled(const i64 *colours, const i64 *factors, i64 ch, i64 n, const i64 *hs,
                    const i64 *ws, float *line);
void ls_push_disk_levels(const i64 *colours, const i64 *weights, const i64 *spans, i64 ch, i64 n,
                         const i64 *hs, const i64 *ws, float *xtop);
void ls_srgb8_rgba(const float *v, i64 n, i64 ch, const uint8_t *table, uint8_t *out);
/* Which instruction set this build was compiled for (0 portable, 1 x86-64-v3 / AVX2, 2 x86-64-v4
 * / AVX-512), and whether the CPU running it has what the AVX2 / AVX-512 build needs (1) or
 * not (0). */
int ls_isa(void);
int ls_cpu_avx2(void);
int ls_cpu_avx512(void);
/* A known answer (the build's self-test, setup.py): 1 when a tiny bake step gives its bits. */
int ls_selftest(void);
/* END DECLARATIONS */
#endif
