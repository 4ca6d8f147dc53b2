/* The bake's per-texel loops, compiled when litsphere is installed (setup.py: a cffi module per
 * instruction set, chosen at import by litsphere.core.native.kernels; declarations in kernel.h).
 *
 * Every function does, element by element, the very float operations of the numpy code it
 * replaces, in the same order and the same precision (float32 where numpy uses float32, double
 * where it uses float64, scipy's double line buffers for the Gaussian), so the results are bit
 * for bit those of numpy. That needs -ffp-contract=off (no fused multiply-add) and no fast-math
 * (-fno-trapping-math only lets comparisons be vectorized: no result changes);
 * vectorizing element-wise loops does not change a bit. Arrays are float32 / float64 / int64 with
 * strides in elements. No function allocates, keeps state or calls back into Python:
 * cffi releases the GIL around each call, so two threads can run two bands of one step.
 */
#include <math.h>
#include <string.h>
#include <stdint.h>
#include "kernel.h"
#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
#include <immintrin.h>
#define LS_AVX512 1 /* the raster's bilinear taps eight at a time (bilinear_x8) */
#else
#define LS_AVX512 0
#endif


/* ------------------------------------------------------------------ sampling (sampling.py) */

/* Premultiplied rgba of one image at pixel position (x, y), nearest filter: sample_planes for
 * one point. px: (4, h·w) float32 channel planes (SourceImage.premultiplied_planes()); outside
 * the image (NaN too) zeros. (The bilinear filter: bilinear_at / bilinear_x8 below.) */
static inline void nearest_at(const float *px, i64 w, i64 h, double x, double y, float out[4]) {
    if (!(x >= 0.0 && x <= (double)w && y >= 0.0 && y <= (double)h)) { /* NaN: outside */
        out[0] = out[1] = out[2] = out[3] = 0.0f;
        return;
    }
    i64 i = (i64)x, j = (i64)y;
    if (i > w - 1) i = w - 1;
    if (j > h - 1) j = h - 1;
    const float *p = px + j * w + i;
    for (int c = 0; c < 4; c++) out[c] = p[c * w * h];
}

/* One sample into texel cc of a layer row (its value) or of a grid row ('over' it: the very
 * operations of ls_over); out: 4 planes ``total`` apart. */
static inline void put_texel(float *out, i64 total, i64 cc, const float rgba[4], int over) {
    float *o = out + cc;
    if (over) {
        const float keep = 1.0f - rgba[3];
        for (int c = 0; c < 4; c++) {
            const float v = o[c * total] * keep;
            o[c * total] = v + rgba[c];
        }
    } else {
        for (int c = 0; c < 4; c++) o[c * total] = rgba[c];
    }
}

/* ------------------------------------------------------------------ raster (raster.py) */

/* Pass 2a of ls_raster for one box row, element-wise over its bw texels (vectorized): the
 * antipode test, the piece, its homography and the planar point (u, v) where it is in front.
 * rim: 1 where the antipodal triangle would be taken; pos: 1 where w > 0 (u, v are used only
 * there). The very operations, in the same order, of a per-sample loop. */
static void row_points(i64 bw, const double *restrict xs, double y, const double *restrict nz,
                       const double *restrict T, const double *restrict G,
                       const double *restrict H, double *restrict us, double *restrict vs,
                       double *restrict rim, double *restrict pos) {
    double Hc[36], Gc[9];
    const double Ta = T[3], Tb = T[7], Tc = T[11];
    for (int e = 0; e < 36; e++) Hc[e] = H[e];
    for (int e = 0; e < 9; e++) Gc[e] = G[e];
    for (i64 cc = 0; cc < bw; cc++) {
        const double px = xs[cc], py = y, pz = nz[cc];
        double s = Ta * px;
        s += Tb * py;
        s += Tc * pz;
        const double g0 = Gc[0] * px + Gc[3] * py + Gc[6] * pz;
        const double g1 = Gc[1] * px + Gc[4] * py + Gc[7] * pz;
        const double g2 = Gc[2] * px + Gc[5] * py + Gc[8] * pz;
#define PIECE(j) (g0 > 0.0 ? Hc[j] : g1 > 0.0 ? Hc[9 + (j)] : g2 > 0.0 ? Hc[18 + (j)] : Hc[27 + (j)])
        const double hx = PIECE(0) * px + PIECE(3) * py + PIECE(6) * pz;
        const double hy = PIECE(1) * px + PIECE(4) * py + PIECE(7) * pz;
        const double hw = PIECE(2) * px + PIECE(5) * py + PIECE(8) * pz;
#undef PIECE
        us[cc] = hx / hw;
        vs[cc] = hy / hw;
        rim[cc] = pz < 1e-3 && s <= 0.0 ? 1.0 : 0.0;
        pos[cc] = hw > 0.0 ? 1.0 : 0.0;
    }
}

/* The bilinear sample of ``sample`` at (x, y) with every load in bounds (a point outside the
 * image, or behind (front 0), reads pixel 0 and gives zeros); channels unrolled, no branch. */
static inline void bilinear_at(const float *restrict px, i64 w, i64 h, int opaque, double x,
                               double y, int front, float rgba[4]) {
    const int smp = front & (x >= 0.0) & (x <= (double)w) & (y >= 0.0) & (y <= (double)h);
    double fx = x - 0.5, fy = y - 0.5;
    fx = fx >= 0.0 ? fx : 0.0; /* np.maximum(x - 0.5, 0.0) */
    fy = fy >= 0.0 ? fy : 0.0;
    fx = smp ? fx : 0.0;
    fy = smp ? fy : 0.0;
    const i64 i0 = (i64)fx, j0 = (i64)fy, plane = w * h;
    const float ax = (float)(fx - (double)i0), ay = (float)(fy - (double)j0);
    const i64 t0 = j0 * w + i0, t1 = t0 + (i0 < w - 1 ? 1 : 0);
    const i64 t2 = t0 + (j0 < h - 1 ? w : 0), t3 = t2 + (t1 - t0);
#define LERP2(c)                                                                               \
    do {                                                                                       \
        const float *pc = px + (c) * plane;                                                    \
        float top = pc[t0];                                                                    \
        top += ax * (pc[t1] - top);                                                            \
        float bot = pc[t2];                                                                    \
        bot += ax * (pc[t3] - bot);                                                            \
        bot -= top;                                                                            \
        bot *= ay;                                                                             \
        bot += top;                                                                            \
        rgba[c] = smp ? bot : 0.0f;                                                            \
    } while (0)
    LERP2(0);
    LERP2(1);
    LERP2(2);
    LERP2(3);
#undef LERP2
    rgba[3] = opaque ? (smp ? 1.0f : 0.0f) : rgba[3];
}

#if LS_AVX512
/* bilinear_at for the covered texels cols[0 .. 8⌊m/8⌋) eight at a time with AVX-512 gathers
 * and scatters, written as row_bilinear writes them: the same operations lane by lane, so the
 * same bits. Returns how many texels it did (the rest is row_bilinear's). */
static i64 bilinear_x8(i64 m, const int32_t *restrict cols, const double *restrict pos,
                       const double *restrict us, const double *restrict vs,
                       const float *restrict px, i64 w, i64 h, int opaque,
                       float *restrict out, i64 total, int over) {
    const i64 plane = w * h, n8 = m - m % 8;
    const __m512d zero = _mm512_setzero_pd(), half = _mm512_set1_pd(0.5);
    const __m512d wd = _mm512_set1_pd((double)w), hd = _mm512_set1_pd((double)h);
    const __m512i wm1 = _mm512_set1_epi64(w - 1), hm1 = _mm512_set1_epi64(h - 1);
    const __m512i wv = _mm512_set1_epi64(w), one = _mm512_set1_epi64(1);
    const __m256 fzero = _mm256_setzero_ps(), fone = _mm256_set1_ps(1.0f);
    for (i64 q = 0; q < n8; q += 8) {
        const __m256i cc = _mm256_loadu_si256((const __m256i *)(cols + q));
        const __m512d x = _mm512_i32gather_pd(cc, us, 8), y = _mm512_i32gather_pd(cc, vs, 8);
        const __m512d pv = _mm512_i32gather_pd(cc, pos, 8);
        __mmask8 smp = _mm512_cmp_pd_mask(pv, zero, _CMP_NEQ_UQ);
        smp &= _mm512_cmp_pd_mask(x, zero, _CMP_GE_OQ) & _mm512_cmp_pd_mask(x, wd, _CMP_LE_OQ);
        smp &= _mm512_cmp_pd_mask(y, zero, _CMP_GE_OQ) & _mm512_cmp_pd_mask(y, hd, _CMP_LE_OQ);
        __m512d fx = _mm512_sub_pd(x, half), fy = _mm512_sub_pd(y, half);
        fx = _mm512_maskz_mov_pd(_mm512_cmp_pd_mask(fx, zero, _CMP_GE_OQ) & smp, fx);
        fy = _mm512_maskz_mov_pd(_mm512_cmp_pd_mask(fy, zero, _CMP_GE_OQ) & smp, fy);
        const __m512i i0 = _mm512_cvttpd_epi64(fx), j0 = _mm512_cvttpd_epi64(fy);
        const __m256 ax = _mm512_cvtpd_ps(_mm512_sub_pd(fx, _mm512_cvtepi64_pd(i0)));
        const __m256 ay = _mm512_cvtpd_ps(_mm512_sub_pd(fy, _mm512_cvtepi64_pd(j0)));
        const __m512i t0 = _mm512_add_epi64(_mm512_mullo_epi64(j0, wv), i0);
        const __m512i t1 = _mm512_mask_add_epi64(t0, _mm512_cmplt_epi64_mask(i0, wm1), t0, one);
        const __m512i t2 = _mm512_mask_add_epi64(t0, _mm512_cmplt_epi64_mask(j0, hm1), t0, wv);
        const __m512i t3 = _mm512_add_epi64(t2, _mm512_sub_epi64(t1, t0));
        __m256 rgba[4];
        for (int c = 0; c < 4; c++) {
            const float *pc = px + c * plane;
            const __m256 g0 = _mm512_i64gather_ps(t0, pc, 4), g1 = _mm512_i64gather_ps(t1, pc, 4);
            const __m256 g2 = _mm512_i64gather_ps(t2, pc, 4), g3 = _mm512_i64gather_ps(t3, pc, 4);
            __m256 top = _mm256_add_ps(g0, _mm256_mul_ps(ax, _mm256_sub_ps(g1, g0)));
            __m256 bot = _mm256_add_ps(g2, _mm256_mul_ps(ax, _mm256_sub_ps(g3, g2)));
            bot = _mm256_add_ps(_mm256_mul_ps(_mm256_sub_ps(bot, top), ay), top);
            rgba[c] = _mm256_maskz_mov_ps(smp, bot);
        }
        if (opaque) rgba[3] = _mm256_mask_mov_ps(fzero, smp, fone);
        if (over) {
            const __m256 keep = _mm256_sub_ps(fone, rgba[3]);
            for (int c = 0; c < 4; c++) {
                float *oc = out + c * total;
                const __m256 o = _mm256_i32gather_ps(oc, cc, 4);
                _mm256_i32scatter_ps(oc, cc, _mm256_add_ps(_mm256_mul_ps(o, keep), rgba[c]), 4);
            }
        } else {
            for (int c = 0; c < 4; c++) _mm256_i32scatter_ps(out + c * total, cc, rgba[c], 4);
        }
    }
    return n8;
}
#endif

/* Pass 2b-c of ls_raster, bilinear: the covered texels of a box row (mask set, not the
 * antipode) compressed into cols, then per covered texel the sample (vectorized, gathers)
 * written into the layer row or 'over' the grid row (out: 4 planes ``total`` apart). Returns
 * how many texels were covered. */
static i64 row_bilinear(i64 bw, const uint8_t *restrict mask, const double *restrict rim,
                        const double *restrict pos, const double *restrict us,
                        const double *restrict vs, const float *restrict px, i64 w, i64 h,
                        int opaque, float *restrict out, i64 total, int over,
                        int32_t *restrict cols) {
    i64 m = 0;
    for (i64 cc = 0; cc < bw; cc++) {
        cols[m] = (int32_t)cc;
        m += mask[cc] & (rim[cc] == 0.0);
    }
    i64 q0 = 0;
#if LS_AVX512
    q0 = bilinear_x8(m, cols, pos, us, vs, px, w, h, opaque, out, total, over);
#endif
    for (i64 q = q0; q < m; q++) {
        float rgba[4];
        bilinear_at(px, w, h, opaque, us[cols[q]], vs[cols[q]], pos[cols[q]] != 0.0, rgba);
        put_texel(out, total, cols[q], rgba, over);
    }
    return m;
}

/* The layers of rasterize_many: for each work item (one triangle's box, or a row band of it) the
 * inside test per sub-sample, then per covered sample the antipode test, the piece, the
 * homography and the sample, written channel-first into ``buffer`` (4 planes of ``total``).
 *
 * work: (n_work, 9) int64 rows: item, triangle, image, box row j0, box column i0 (sub-samples
 *   on the (R k)² grid), first and last + 1 row of the band (within the box), box width, offset
 *   of the box in a buffer plane.
 * tests64, tests32: (n, 3, 4) edge planes (Prepared.tests) in float64 and float32; corners:
 *   (n, 3, 3); hom: (n, 4, 3, 3); small: (n,) 1 where the inside test runs in float64.
 * ax, ay: (N,) float64 sub-sample coordinates; ax32, ay32 their float32 copies.
 * images: n_img addresses of (4, h·w) float32 pixel planes, their widths, heights, opaque flags.
 * covered: (n_work,) set to 1 when the band kept a sample. Every texel of the bands is written
 *   (0 where nothing is covered), so ``buffer`` need not be zeroed.
 * scratch: 7 · (widest box) doubles.
 */
void ls_raster(i64 n_work, const i64 *work, const double *tests64, const float *tests32,
               const double *corners, const double *hom, const uint8_t *small, const double *ax,
               const double *ay, const float *ax32, const float *ay32, const i64 *img_ptr,
               const i64 *img_w, const i64 *img_h, const i64 *img_opaque, int filter,
               double tol64, float tol32, float *buffer, i64 total, i64 grid_n,
               uint8_t *covered, double *scratch) {
    double *nzrow = scratch;
    for (i64 k = 0; k < n_work; k++) {
        const i64 *wk = work + 9 * k;
        const i64 t = wk[1], im = wk[2], j0 = wk[3], i0 = wk[4], lo = wk[5], hi = wk[6];
        const i64 bw = wk[7], start = wk[8];
        const double *T = tests64 + 12 * t;
        const float *T32 = tests32 + 12 * t;
        const double *G = corners + 9 * t;
        const double *H = hom + 36 * t;
        const float *pix = (const float *)(intptr_t)img_ptr[im];
        const i64 iw = img_w[im], ih = img_h[im];
        const int opq = (int)img_opaque[im];
        const int use64 = small[t] != 0;
        uint8_t *mask = (uint8_t *)(nzrow + bw);
        double *us = nzrow + 2 * bw, *vs = nzrow + 3 * bw;
        double *rim = nzrow + 4 * bw, *pos = nzrow + 5 * bw;
        int32_t *cols = (int32_t *)(nzrow + 6 * bw);
        const double *xs = ax + i0;
        const float *xs32 = ax32 + i0;
        uint8_t any = 0;
        for (i64 rr = lo; rr < hi; rr++) {
            const double y = ay[j0 + rr];
            const float y32 = ay32[j0 + rr];
            /* pass 1, branch-free (vectorized): nz and the inside test of the whole box row */
            if (use64) {
                for (i64 cc = 0; cc < bw; cc++) {
                    const double x = xs[cc], r2 = y * y + x * x, m = 1.0 - r2;
                    const double nz = sqrt(m > 0.0 ? m : 0.0);
                    double d0 = T[0] * x + T[4] * y, d1 = T[1] * x + T[5] * y;
                    double d2 = T[2] * x + T[6] * y;
                    d0 += T[8] * nz;
                    d1 += T[9] * nz;
                    d2 += T[10] * nz;
                    nzrow[cc] = nz;
                    int ok = r2 <= 1.0;
                    ok &= d0 >= tol64;
                    ok &= d1 >= tol64;
                    ok &= d2 >= tol64;
                    mask[cc] = (uint8_t)ok;
                }
            } else {
                for (i64 cc = 0; cc < bw; cc++) {
                    const double x = xs[cc], r2 = y * y + x * x, m = 1.0 - r2;
                    const double nz = sqrt(m > 0.0 ? m : 0.0);
                    const float x32 = xs32[cc], nz32 = (float)nz;
                    float d0 = T32[0] * x32 + T32[4] * y32, d1 = T32[1] * x32 + T32[5] * y32;
                    float d2 = T32[2] * x32 + T32[6] * y32;
                    d0 += T32[8] * nz32;
                    d1 += T32[9] * nz32;
                    d2 += T32[10] * nz32;
                    nzrow[cc] = nz;
                    int ok = r2 <= 1.0;
                    ok &= d0 >= tol32;
                    ok &= d1 >= tol32;
                    ok &= d2 >= tol32;
                    mask[cc] = (uint8_t)ok;
                }
            }
            /* pass 2: the covered samples. Layers: the row is zeroed first, while it is in
             * cache. Composite (grid_n > 0): each sample goes 'over' the grid's texel, the very
             * operations of ls_over (a sample not covered would add 0 over 1 - 0: no change). */
            float *out;
            if (grid_n > 0) {
                out = buffer + (j0 + rr) * grid_n + i0;
            } else {
                out = buffer + start + rr * bw;
                for (int c = 0; c < 4; c++) memset(out + c * total, 0, (size_t)bw * sizeof(float));
            }
            /* only the span of the row from its first to its last inside texel */
            i64 c0 = 0, c1 = bw;
            while (c0 < bw && !mask[c0]) c0++;
            while (c1 > c0 && !mask[c1 - 1]) c1--;
            if (c0 == c1) continue;
            row_points(c1 - c0, xs + c0, y, nzrow + c0, T, G, H, us + c0, vs + c0, rim + c0,
                       pos + c0);
            /* 2b-c: the samples, into the layer or 'over' the grid */
            if (filter == 0) {
                any |= row_bilinear(c1 - c0, mask + c0, rim + c0, pos + c0, us + c0, vs + c0, pix,
                                    iw, ih, opq, out + c0, total, grid_n > 0, cols) > 0;
                continue;
            }
            for (i64 cc = c0; cc < c1; cc++) { /* nearest */
                if (!mask[cc] || rim[cc] != 0.0) continue;
                any = 1;
                float rgba[4] = {0.0f, 0.0f, 0.0f, 0.0f};
                if (pos[cc] != 0.0) nearest_at(pix, iw, ih, us[cc], vs[cc], rgba);
                put_texel(out, total, cc, rgba, grid_n > 0);
            }
        }
        covered[k] = any;
    }
}

/* ------------------------------------------------------------------ composite (bake.py) */

/* dst = src 'over' dst for n pairs of (4, h, w) views: dst *= 1 - src[3]; dst += src.
 * ptr: (n, 2) addresses (dst, src); strides: (n, 6) channel, row, column strides of dst and src
 * in floats; shape: (n, 2) h, w. */
void ls_over(i64 n, const i64 *ptr, const i64 *strides, const i64 *shape) {
    for (i64 k = 0; k < n; k++) {
        float *dst = (float *)(intptr_t)ptr[2 * k];
        const float *src = (const float *)(intptr_t)ptr[2 * k + 1];
        const i64 *s = strides + 6 * k;
        const i64 h = shape[2 * k], w = shape[2 * k + 1];
        if (s[2] == 1 && s[5] == 1) { /* contiguous rows: vectorized */
            for (i64 r = 0; r < h; r++) {
                const float *sa = src + 3 * s[3] + r * s[4];
                for (int c = 0; c < 4; c++) {
                    float *d = dst + c * s[0] + r * s[1];
                    const float *sc = src + c * s[3] + r * s[4];
                    for (i64 q = 0; q < w; q++) {
                        float v = d[q] * (1.0f - sa[q]);
                        d[q] = v + sc[q];
                    }
                }
            }
            continue;
        }
        for (i64 r = 0; r < h; r++) {
            const float *sa = src + 3 * s[3] + r * s[4];
            for (int c = 0; c < 4; c++) {
                float *d = dst + c * s[0] + r * s[1];
                const float *sc = src + c * s[3] + r * s[4];
                for (i64 q = 0; q < w; q++) {
                    float v = d[q * s[2]] * (1.0f - sa[q * s[5]]);
                    d[q * s[2]] = v + sc[q * s[5]];
                }
            }
        }
    }
}

/* ------------------------------------------------------------------ pull-push (fill.py) */

/* _reduce2 of channels [c0, c1) of src (ch, h, w) with strides (sc, sr) (columns contiguous) into
 * dst (ch, ceil(h/2), ceil(w/2)) with strides (dc, dr); an axis of length 1 is left as it is.
 * Rows first (float32 line in ``line``, w floats), then columns: taps (1, 3, 3, 1) / 4. */
void ls_reduce2(const float *src, i64 c0, i64 c1, i64 h, i64 w, i64 sc, i64 sr, float *dst,
                i64 dc, i64 dr, float *line) {
    const float q3 = 0.75f, q1 = 0.25f;
    const i64 mh = h > 1 ? (h + 1) / 2 : h, mw = w > 1 ? (w + 1) / 2 : w;
    for (i64 c = c0; c < c1; c++) {
        for (i64 i = 0; i < mh; i++) {
            const float *e = src + c * sc + (h > 1 ? 2 * i : i) * sr;
            const float *row = e;
            if (h > 1) {
                for (i64 x = 0; x < w; x++) line[x] = e[x] * q3;
                if (2 * i + 1 < h)
                    for (i64 x = 0; x < w; x++) line[x] += e[sr + x] * q3;
                if (i >= 1)
                    for (i64 x = 0; x < w; x++) line[x] += e[x - sr] * q1;
                if (i + 1 < mh)
                    for (i64 x = 0; x < w; x++) line[x] += e[2 * sr + x] * q1;
                row = line;
            }
            float *out = dst + c * dc + i * dr;
            if (w == 1) {
                out[0] = row[0];
                continue;
            }
            for (i64 x = 0; x < mw; x++) {
                float v = row[2 * x] * q3;
                if (2 * x + 1 < w) v += row[2 * x + 1] * q3;
                if (x >= 1) v += row[2 * x - 1] * q1;
                if (x + 1 < mw) v += row[2 * x + 2] * q1;
                out[x] = v;
            }
        }
    }
}

/* The clamp factor of weight d: min(d, 1) / (d > 0 ? d : 1). */
static inline float clamp_factor(float d) { return (d > 1.0f ? 1.0f : d) / (d > 0.0f ? d : 1.0f); }

/* _clamp: q (ch + 1, n) with plane stride s; the weight (last plane) at most 1, the colour
 * scaled with it: every plane times clamp_factor(w). */
void ls_clamp(float *q, i64 ch, i64 n, i64 s) {
    float *den = q + ch * s;
    for (i64 i = 0; i < n; i++) {
        const float f = clamp_factor(den[i]);
        for (i64 c = 0; c <= ch; c++) q[c * s + i] *= f;
    }
}

/* A pyramid's top: x = colour / (w > 0 ? w : 1) for the n texels of ch colour planes (plane
 * stride n) and the weight w. */
static void top_colour(const float *colour, const float *w, i64 ch, i64 n, float *x) {
    for (i64 c = 0; c < ch; c++)
        for (i64 i = 0; i < n; i++) x[c * n + i] = colour[c * n + i] / (w[i] > 0.0f ? w[i] : 1.0f);
}

static inline i64 other_tap(i64 f, i64 m) {
    i64 o = (f >> 1) - 1 + 2 * (f & 1);
    return o < 0 ? 0 : (o > m - 1 ? m - 1 : o);
}

/* _blend(p, wgt, _up2(x, (h, w))) for channels [c0, c1): the bilinear 1:2 expansion of coarse
 * x (ch, hc, wc) (contiguous; columns first, then rows; an axis already of its length is left)
 * times 1 − wgt, plus p; p (ch, h, w) strides (pc, pr), wgt (h, w) stride wr, out (ch, h, w)
 * strides (oc, orow). scratch: hc·w floats. */
void ls_up2_blend(const float *x, i64 c0, i64 c1, i64 hc, i64 wc, const float *p, i64 pc, i64 pr,
                  const float *wgt, i64 wr, float *out, i64 oc, i64 orow, i64 h, i64 w,
                  float *scratch) {
    const float q3 = 0.75f, q1 = 0.25f;
    for (i64 c = c0; c < c1; c++) {
        const float *xc = x + c * hc * wc;
        const float *cols = xc; /* (hc, w) after the column expansion */
        if (wc != w) {
            for (i64 r = 0; r < hc; r++) {
                const float *a = xc + r * wc;
                float *o = scratch + r * w;
                for (i64 f = 0; f < w; f++) {
                    float v = a[f >> 1] * q3;
                    v += a[other_tap(f, wc)] * q1;
                    o[f] = v;
                }
            }
            cols = scratch;
        }
        for (i64 r = 0; r < h; r++) {
            const float *pw = wgt + r * wr;
            const float *pp = p + c * pc + r * pr;
            float *o = out + c * oc + r * orow;
            if (hc != h) {
                const float *a = cols + (r >> 1) * w, *b = cols + other_tap(r, hc) * w;
                for (i64 f = 0; f < w; f++) {
                    float v = a[f] * q3;
                    v += b[f] * q1;
                    v *= 1.0f - pw[f];
                    o[f] = v + pp[f];
                }
            } else {
                const float *a = cols + r * w;
                for (i64 f = 0; f < w; f++) {
                    float v = a[f] * (1.0f - pw[f]);
                    o[f] = v + pp[f];
                }
            }
        }
    }
}

/* The small levels of a pull in one call: level l (ch + 1, hs[l], ws[l]) contiguous at levels[l]
 * (level 0 already reduced from the finer one) is clamped (ls_clamp), then reduced into level
 * l + 1 (ls_reduce2), down to the last: the same calls, in the same order, as fill.py makes them
 * one at a time. line: ws[0] floats. */
void ls_pull_levels(const i64 *levels, i64 ch, i64 n, const i64 *hs, const i64 *ws, float *line) {
    for (i64 l = 0; l < n; l++) {
        float *q = (float *)levels[l];
        const i64 s = hs[l] * ws[l];
        ls_clamp(q, ch, s, s);
        if (l + 1 < n)
            ls_reduce2(q, 0, ch + 1, hs[l], ws[l], s, ws[l], (float *)levels[l + 1],
                       hs[l + 1] * ws[l + 1], ws[l + 1], line);
    }
}

/* The push over the small levels in one call, as fill._push_compiled steps it: at the top
 * (level n - 1) x = p / (w > 0 ? w : 1), then level after level down to level 0
 * x = p + (1 - w)·up(x) (ls_up2_blend), each level (ch + 1, hs[l], ws[l]) contiguous at
 * levels[l] (colour planes, then the weight). The last x, (ch, hs[0], ws[0]), goes to out;
 * xa, xb: ch·hs[0]·ws[0] floats each, scratch: (hs[0] + 1)·ws[0]. */
void ls_push_levels(const i64 *levels, i64 ch, i64 n, const i64 *hs, const i64 *ws, float *out,
                    float *xa, float *xb, float *scratch) {
    const float *top = (const float *)levels[n - 1];
    const i64 st = hs[n - 1] * ws[n - 1];
    float *x = n == 1 ? out : xa;
    top_colour(top, top + ch * st, ch, st, x);
    for (i64 l = n - 2; l >= 0; l--) {
        const float *q = (const float *)levels[l];
        const i64 s = hs[l] * ws[l];
        float *y = l == 0 ? out : (x == xa ? xb : xa);
        ls_up2_blend(x, 0, ch, hs[l + 1], ws[l + 1], q, s, ws[l], q + ch * s, ws[l], y, s, ws[l],
                     hs[l], ws[l], scratch);
        x = y;
    }
}

static inline i64 tap_near(i64 f, i64 m) { return (f >> 1) < m - 1 ? (f >> 1) : m - 1; }

static inline i64 tap_other(i64 near, i64 f, i64 m) {
    i64 o = near - 1 + 2 * (f & 1);
    return o < 0 ? 0 : (o > m - 1 ? m - 1 : o);
}

/* The bilinear 1:2 expansion at one fine texel from its four coarse taps: rows near (an) and
 * other (ao) of the coarse level, columns in (near) and io (other), as _up_at computes it. */
static inline float up_at(const float *an, const float *ao, i64 in, i64 io) {
    const float q3 = 0.75f, q1 = 0.25f;
    float near = an[in] * q3;
    near += an[io] * q1;
    float oth = ao[in] * q3;
    oth += ao[io] * q1;
    near *= q3;
    oth *= q1;
    return near + oth;
}

/* The push at n holes only (_tap_indices, _up_at and the hole update): for channels [c0, c1)
 * of coarse x (ch, hc, wc) and of out (ch, plane stride os), with w0 the fine (·, wf) weight,
 * out[c][hole] += (1 − w0[hole]) · up, where up is the bilinear expansion at the hole from its
 * four coarse taps. holes: n flat indices into the fine (hf, wf) level. */
void ls_push_holes(const float *x, i64 c0, i64 c1, i64 hc, i64 wc, i64 wf, i64 n,
                   const i64 *holes, const float *w0, float *out, i64 os) {
    for (i64 k = 0; k < n; k++) {
        const i64 hole = holes[k], j = hole / wf, i = hole % wf;
        const i64 jn = tap_near(j, hc), jo = tap_other(jn, j, hc);
        const i64 in = tap_near(i, wc), io = tap_other(in, i, wc);
        const float keep = 1.0f - w0[hole];
        for (i64 c = c0; c < c1; c++) {
            const float *xc = x + c * hc * wc;
            float *o = out + c * os;
            o[hole] = o[hole] + keep * up_at(xc + jn * wc, xc + jo * wc, in, io);
        }
    }
}

/* e[f] = a[f >> 1]·0.75 + a[other_tap(f, wc)]·0.25 for f < w (the column half of ls_up2_blend's
 * expansion), even and odd f apart so the inner loops have no clamp (vectorized). */
static void expand_columns(const float *restrict a, i64 wc, i64 w, float *restrict e) {
    const float q3 = 0.75f, q1 = 0.25f;
    for (i64 f = 0; f < w && f < 2; f++) { /* the first coarse cell: its clamped taps */
        float v = a[0] * q3;
        v += a[other_tap(f, wc)] * q1;
        e[f] = v;
    }
    const i64 k1 = (w - 1) / 2 < wc - 1 ? (w - 1) / 2 : wc - 1; /* cells 1 .. k1 - 1 unclamped */
    for (i64 k = 1; k < k1; k++) {
        float v = a[k] * q3;
        v += a[k - 1] * q1;
        float u = a[k] * q3;
        u += a[k + 1] * q1;
        e[2 * k] = v;
        e[2 * k + 1] = u;
    }
    for (i64 f = k1 > 1 ? 2 * k1 : 2; f < w; f++) {
        float v = a[f >> 1] * q3;
        v += a[other_tap(f, wc)] * q1;
        e[f] = v;
    }
}

/* One fine row of the last push step for one channel (vectorized): A, B the column-expanded
 * coarse rows above and below (B unused when the rows were not halved, ``rows2`` 0). */
static void push_row(i64 w, const float *restrict A, const float *restrict B, int rows2,
                     const float *restrict p, const float *restrict pw,
                     const uint8_t *restrict pm, int clip, float *restrict o, i64 ocol) {
    const float q3 = 0.75f, q1 = 0.25f;
    for (i64 f = 0; f < w; f++) {
        float up = A[f];
        if (rows2) {
            up = A[f] * q3;
            up += B[f] * q1;
        }
        up *= 1.0f - pw[f];
        const float v0 = p[f];
        const float filled = up + v0;
        const int fill = (pw[f] < 1.0f) & (pm ? pm[f] != 0 : 1);
        float v = fill ? filled : v0;
        if (clip) { /* np.clip: NaN stays, max then min */
            float cv = v > 0.0f ? v : 0.0f;
            cv = cv < 1.0f ? cv : 1.0f;
            v = v == v ? cv : v;
        }
        o[f * ocol] = v;
    }
}

/* o[3f + c] = line c [f] for c = 0, 1, 2 (vectorized). */
static void interleave3(i64 w, const float *restrict a, const float *restrict b,
                        const float *restrict c, float *restrict o) {
    for (i64 f = 0; f < w; f++) {
        o[3 * f] = a[f];
        o[3 * f + 1] = b[f];
        o[3 * f + 2] = c[f];
    }
}

/* The last push step over fine rows [lo, hi), written where the caller wants it: for channels
 * [0, ch), out = p + (1 − wgt)·up(x) at the texels that are filled (wgt < 1 and, when ``where``
 * is not NULL, where[texel] != 0), else p; clamped to [0, 1] when ``clip``. up(x) is the
 * bilinear 1:2 expansion of ls_up2_blend (columns, then rows; an axis already of its length is
 * left), so each value is bit for bit that of ls_up2_blend or ls_push_holes. x (ch, hc, wc)
 * contiguous; p (ch, h, w) strides (pc, pr); wgt and where (h, w) with row strides wr; out
 * element (c, row, col) at out[c·oc + row·orow + col·ocol] (channel-last: oc 1, ocol ch).
 * scratch: ch · (rows of x the band reads + 1) · w floats: those rows column-expanded, and
 * one line per channel. */
void ls_push_final(const float *x, i64 ch, i64 hc, i64 wc, const float *p, i64 pc, i64 pr,
                   const float *wgt, i64 wr, const uint8_t *where, i64 h, i64 w, float *out,
                   i64 oc, i64 orow, i64 ocol, int clip, i64 lo, i64 hi, float *scratch) {
    const int rows2 = hc != h;
    const i64 c_lo = rows2 ? ((lo >> 1) - 1 > 0 ? (lo >> 1) - 1 : 0) : lo;
    const i64 c_hi = rows2 ? (((hi - 1) >> 1) + 2 < hc ? ((hi - 1) >> 1) + 2 : hc) : hi;
    const i64 nrows = c_hi - c_lo;
    for (i64 c = 0; c < ch; c++) {
        for (i64 cr = c_lo; cr < c_hi; cr++) {
            const float *a = x + (c * hc + cr) * wc;
            float *e = scratch + (c * nrows + cr - c_lo) * w;
            if (wc != w) {
                expand_columns(a, wc, w, e);
            } else {
                for (i64 f = 0; f < w; f++) e[f] = a[f];
            }
        }
    }
    /* rgb written channel-last: each channel into a line, then the three lines interleaved */
    const int rgb_last = ch == 3 && oc == 1 && ocol == 3;
    float *lines = scratch + ch * nrows * w;
    for (i64 r = lo; r < hi; r++) {
        const i64 rn = rows2 ? r >> 1 : r, ro = rows2 ? other_tap(r, hc) : r;
        for (i64 c = 0; c < ch; c++) {
            const float *A = scratch + (c * nrows + rn - c_lo) * w;
            const float *B = scratch + (c * nrows + ro - c_lo) * w;
            float *o = rgb_last ? lines + c * w : out + c * oc + r * orow;
            push_row(w, A, B, rows2, p + c * pc + r * pr, wgt + r * wr,
                     where ? where + r * wr : 0, clip, o, rgb_last ? 1 : ocol);
        }
        if (rgb_last) interleave3(w, lines, lines + w, lines + 2 * w, out + r * orow);
    }
}

/* ------------------------------------------------------------------ Gaussian (blur.py) */

#define GB 32

#if (defined(__GNUC__) || defined(__clang__)) && !defined(LS_SCALAR_BLOCKS)
/* Blocks of GB = 32 lanes, 4 vectors of 8 doubles (GNU vector extensions: AVX-512 ops, or two
 * AVX ones each, or scalar code where there is no SIMD): four independent sums in flight hide
 * the latency of the adds. Each lane does the scalar code's operations in the scalar order. */
typedef double v8d __attribute__((vector_size(64)));
typedef float v8f __attribute__((vector_size(32)));

static inline v8d ld8(const double *p) {
    v8d v;
    memcpy(&v, p, sizeof v);
    return v;
}

/* The vertical pass for GB consecutive columns: r[0][x]·f[0], then += (r[−d][x] + r[d][x])·f[d]
 * for d = r .. 1 (scipy's order), each row given by its pointer rp[d] (rp[0] the centre,
 * rp[−d] above: rows beyond the edges point at zeros). Rounded to float32, kept as double. */
static inline void vblock(const double *const *rp, i64 x, const double *fw, i64 r, double *o) {
    v8d acc[4];
    for (int k = 0; k < 4; k++) acc[k] = ld8(rp[0] + x + 8 * k) * fw[0];
    for (i64 d = r; d >= 1; d--) {
        const double *au = rp[-d] + x, *ad = rp[d] + x;
        const double f = fw[d];
        for (int k = 0; k < 4; k++) acc[k] += (ld8(au + 8 * k) + ld8(ad + 8 * k)) * f;
    }
    for (int k = 0; k < 4; k++) {
        const v8d v = __builtin_convertvector(__builtin_convertvector(acc[k], v8f), v8d);
        memcpy(o + x + 8 * k, &v, sizeof v);
    }
}

/* The horizontal pass for GB consecutive outputs of the padded line l, rounded to float32. */
static inline void hblock(const double *l, i64 x, const double *fw, i64 r, float *o) {
    v8d acc[4];
    for (int k = 0; k < 4; k++) acc[k] = ld8(l + x + 8 * k) * fw[0];
    for (i64 d = r; d >= 1; d--) {
        const double f = fw[d];
        for (int k = 0; k < 4; k++)
            acc[k] += (ld8(l + x - d + 8 * k) + ld8(l + x + d + 8 * k)) * f;
    }
    for (int k = 0; k < 4; k++) {
        const v8f v = __builtin_convertvector(acc[k], v8f);
        memcpy(o + x + 8 * k, &v, sizeof v);
    }
}
#else
/* No GNU vector extensions (MSVC; or -DLS_SCALAR_BLOCKS, which the tests build to compare): the
 * same operations lane by lane, in the same order, so the same bits. */
static inline void vblock(const double *const *rp, i64 x, const double *fw, i64 r, double *o) {
    for (int j = 0; j < GB; j++) {
        double acc = rp[0][x + j] * fw[0];
        for (i64 d = r; d >= 1; d--) acc += (rp[-d][x + j] + rp[d][x + j]) * fw[d];
        o[x + j] = (double)(float)acc;
    }
}

static inline void hblock(const double *l, i64 x, const double *fw, i64 r, float *o) {
    for (int j = 0; j < GB; j++) {
        double acc = l[x + j] * fw[0];
        for (i64 d = r; d >= 1; d--) acc += (l[x + j - d] + l[x + j + d]) * fw[d];
        o[x + j] = (float)acc;
    }
}
#endif

/* scipy.ndimage.gaussian_filter(img, (0, σ, σ), mode="constant") for output rows [lo, hi):
 * the vertical pass then the horizontal one, each as scipy's correlate1d with a symmetric
 * kernel: double line buffers, out = in[0]·f[0], then += (in[−d] + in[d])·f[d] for
 * d = r .. 1, rounded to float32 after each pass. img (ch, h, w) strides (sc, sr); mult: if not
 * NULL, (h, w) stride mr, the input is img·mult (float32) first; out (ch, h, w) strides
 * (oc, orow), times oscale (h, w) stride osr after the rounding when not NULL.
 * fw: r + 1 weights, fw[d] for offset ±d.
 * span: if not NULL, (h, 2): only the output columns [span[2y], span[2y + 1]) of row y are
 * computed, the rest of the row is written 0 (for callers whose oscale is 0 there: the same
 * values, up to the sign of a zero); each pass then runs only on the columns its output needs.
 * scratch: (2r + 3)·(w + 2r + 2·GB) doubles + (w + GB) floats + 2r + 1 pointers (as doubles).
 * The input rows go through a ring of 2r + 1 rows as doubles, each converted once, so the
 * working set stays in the cache. */
void ls_gaussian(const float *img, i64 ch, i64 h, i64 w, i64 sc, i64 sr, const float *mult,
                 i64 mr, const double *fw, i64 r, float *out, i64 oc, i64 orow,
                 const float *oscale, i64 osr, i64 lo, i64 hi, const i64 *span, double *scratch) {
    const i64 ws = (w + 2 * r + 2 * GB + 7) & ~(i64)7; /* every scratch row's stride: 64 bytes */
    const i64 nring = 2 * r + 1;
    double *ring = scratch;                           /* input row y (times mult): y % nring */
    double *zero = ring + nring * ws;                 /* a row of zeros: the rows beyond edges */
    double *line = zero + ws;                         /* the vertical pass, zero-padded by r */
    float *hout = (float *)(line + ws);               /* the horizontal pass (w + GB) */
    const double **rp = (const double **)(line + ws + (w + GB + 1) / 2) + r; /* rp[−r .. r] */
    double *lc = line + r;
    for (i64 x = 0; x < ws; x++) zero[x] = line[x] = 0.0;
    for (i64 i = 0; i < nring; i++)
        for (i64 x = w; x < ws; x++) ring[i * ws + x] = 0.0;
    for (i64 c = 0; c < ch; c++) {
        const float *ic = img + c * sc;
        i64 next = lo - r > 0 ? lo - r : 0; /* the next input row to convert */
        for (i64 row = lo; row < hi; row++) {
            for (; next <= row + r && next < h; next++) {
                const float *src = ic + next * sr;
                double *dst = ring + (next % nring) * ws;
                if (mult) {
                    const float *m = mult + next * mr;
                    for (i64 x = 0; x < w; x++) dst[x] = (double)(src[x] * m[x]);
                } else {
                    for (i64 x = 0; x < w; x++) dst[x] = (double)src[x];
                }
            }
            float *o = out + c * oc + row * orow;
            i64 s0 = 0, s1 = w;
            if (span) {
                s0 = span[2 * row] > 0 ? span[2 * row] : 0;
                s1 = span[2 * row + 1] < w ? span[2 * row + 1] : w;
            }
            if (s1 <= s0) {
                for (i64 x = 0; x < w; x++) o[x] = 0.0f;
                continue;
            }
            /* the vertical pass on the columns the horizontal one reads; rows beyond the edges
             * are zeros, (v + 0) = v as in scipy's padded line */
            for (i64 d = -r; d <= r; d++) {
                const i64 y = row + d;
                rp[d] = y >= 0 && y < h ? ring + (y % nring) * ws : zero;
            }
            /* (v0 rounded down to 8 lanes: aligned loads; the extra columns are real values) */
            const i64 v0 = (s0 - r > 0 ? s0 - r : 0) & ~(i64)7, v1 = s1 + r < w ? s1 + r : w;
            for (i64 x = v0; x < v1; x += GB) vblock(rp, x, fw, r, lc);
            /* the last block overran v1: beyond w that is the zero padding (what an earlier,
             * wider row left in [v1, w) is never read for a kept output) */
            for (i64 x = v1; x < v1 + GB; x++) lc[x] = 0.0;
            for (i64 x = s0; x < s1; x += GB) hblock(lc, x, fw, r, hout);
            for (i64 x = 0; x < s0; x++) o[x] = 0.0f;
            if (oscale) {
                const float *s = oscale + row * osr;
                for (i64 x = s0; x < s1; x++) o[x] = hout[x] * s[x];
            } else {
                memcpy(o + s0, hout + s0, (size_t)(s1 - s0) * sizeof *o);
            }
            for (i64 x = s1; x < w; x++) o[x] = 0.0f;
        }
    }
}

/* ls_push_holes for the texels of weight < 1 of a disk blur's extension, at any level, found
 * from per-row spans instead of flat indices (no division per hole): in rows [lo, hi) of out
 * (ch, h, w) (plane stride os, row stride w; h = 2hc or 2hc − 1, the same for columns), every
 * column outside [span[2j], span[2j + 1]) gets out += (1 − w0) · up, up the bilinear expansion
 * of coarse x (ch, hc, wc) from its four taps, the very operations of ls_push_holes in its
 * order (and of ls_up2_blend: the same products and sums, commuted). */
void ls_push_disk(const float *x, i64 ch, i64 hc, i64 wc, i64 w, const i64 *span,
                  const float *w0, float *out, i64 os, i64 lo, i64 hi) {
    for (i64 j = lo; j < hi; j++) {
        const i64 jn = tap_near(j, hc), jo = tap_other(jn, j, hc);
        i64 s0 = span[2 * j] > 0 ? span[2 * j] : 0, s1 = span[2 * j + 1] < w ? span[2 * j + 1] : w;
        if (s1 < s0) s1 = s0;
        const float *wr = w0 + j * w;
        for (i64 c = 0; c < ch; c++) {
            const float *xn = x + c * hc * wc + jn * wc, *xo = x + c * hc * wc + jo * wc;
            float *o = out + c * os + j * w;
            for (int part = 0; part < 2; part++) {
                const i64 i0 = part ? s1 : 0, i1 = part ? w : s0;
                for (i64 i = i0; i < i1; i++) {
                    const i64 in = tap_near(i, wc), io = tap_other(in, i, wc);
                    o[i] = o[i] + (1.0f - wr[i]) * up_at(xn, xo, in, io);
                }
            }
        }
    }
}

/* fill._span in integers: for fine indices [a, b) that changed (of n) the coarse cells [*c0, *c1)
 * to recompute and the even-aligned fine slab [*f0, *f1) that computes them with all their taps. */
static void dirty_span(i64 a, i64 b, i64 n, i64 *c0, i64 *c1, i64 *f0, i64 *f1) {
    const i64 m = (n + 1) / 2;
    const i64 lo = a >= 1 ? (a - 1) / 2 : -1; /* Python's (a - 1) // 2 */
    *c0 = lo > 0 ? lo : 0;
    *c1 = b / 2 + 1 < m ? b / 2 + 1 : m;
    *f0 = 2 * (*c0 - 1) > 0 ? 2 * (*c0 - 1) : 0;
    *f1 = 2 * (*c1 + 1) + 2 < n ? 2 * (*c1 + 1) + 2 : n;
}

/* PullPushCache.pull's update of levels 1 .. n - 1 after an edit inside a rectangle, the calls
 * fill.py makes level by level: level l - 1's slab around the changed cells (dirty_span) reduced
 * (ls_reduce2, into ``slab``), the cells kept clamped as ls_clamp does and written into level l,
 * whose changed rectangle is then those cells. Level l is (ch1, hs[l], ws[l]) contiguous at
 * levels[l] (colour planes and the weight); box: rows [box[0], box[1]) and columns [box[2],
 * box[3]) of level 0 that changed. slab: ch1·(hs[1] + 3)·(ws[1] + 3) floats, line: ws[0] + 8. */
void ls_pull_dirty(const i64 *levels, i64 ch1, i64 n, const i64 *hs, const i64 *ws,
                   const i64 *box, float *slab, float *line) {
    i64 r0 = box[0], r1 = box[1], k0 = box[2], k1 = box[3];
    for (i64 l = 1; l < n; l++) {
        if (r1 <= r0 || k1 <= k0) break;
        const i64 H = hs[l - 1], W = ws[l - 1];
        i64 c0, c1, f0, f1, d0, d1, g0, g1;
        dirty_span(r0, r1, H, &c0, &c1, &f0, &f1);
        dirty_span(k0, k1, W, &d0, &d1, &g0, &g1);
        const i64 sh = f1 - f0, sw = g1 - g0;
        const i64 mh = sh > 1 ? (sh + 1) / 2 : sh, mw = sw > 1 ? (sw + 1) / 2 : sw;
        ls_reduce2((const float *)levels[l - 1] + f0 * W + g0, 0, ch1, sh, sw, H * W, W, slab,
                   mh * mw, mw, line);
        float *q = (float *)levels[l];
        const i64 s = hs[l] * ws[l], ss = mh * mw;
        for (i64 i = c0; i < c1; i++) {
            const float *row = slab + (i - f0 / 2) * mw - g0 / 2;
            for (i64 j = d0; j < d1; j++) {
                const float f = clamp_factor(row[(ch1 - 1) * ss + j]);
                for (i64 c = 0; c < ch1; c++) q[c * s + i * ws[l] + j] = row[c * ss + j] * f;
            }
        }
        r0 = c0; r1 = c1; k0 = d0; k1 = d1;
    }
}

/* The disk blur extension's small levels in one call each (blur._extend steps them one by one).
 * Pull: colour level l (ch, hs[l], ws[l]) contiguous at colours[l] is reduced from level l - 1
 * (ls_reduce2) and scaled by that level's clamp factor (factors[l], (hs[l], ws[l])), for l = 1 ..
 * n - 1 (level 0 is given). */
void ls_pull_scaled(const i64 *colours, const i64 *factors, i64 ch, i64 n, const i64 *hs,
                    const i64 *ws, float *line) {
    for (i64 l = 1; l < n; l++) {
        const i64 s = hs[l] * ws[l], sp = hs[l - 1] * ws[l - 1];
        float *q = (float *)colours[l];
        ls_reduce2((const float *)colours[l - 1], 0, ch, hs[l - 1], ws[l - 1], sp, ws[l - 1], q, s,
                   ws[l], line);
        const float *f = (const float *)factors[l];
        for (i64 c = 0; c < ch; c++)
            for (i64 i = 0; i < s; i++) q[c * s + i] *= f[i];
    }
}

/* Push: x = colour / (w > 0 ? w : 1) at the top (level n - 1, weight weights[n - 1]) into xtop
 * (ch·hs[n-1]·ws[n-1] floats), then for l = n - 2 .. 0 the push in place on colour level l where
 * its weight is < 1 (ls_push_disk with that level's spans, (hs[l], 2) int64 at spans[l]), each
 * level then the coarse one of the next. */
void ls_push_disk_levels(const i64 *colours, const i64 *weights, const i64 *spans, i64 ch, i64 n,
                         const i64 *hs, const i64 *ws, float *xtop) {
    const i64 st = hs[n - 1] * ws[n - 1];
    const float *top = (const float *)colours[n - 1], *tw = (const float *)weights[n - 1];
    top_colour(top, tw, ch, st, xtop);
    const float *x = xtop;
    for (i64 l = n - 2; l >= 0; l--) {
        float *q = (float *)colours[l];
        ls_push_disk(x, ch, hs[l + 1], ws[l + 1], ws[l], (const i64 *)spans[l],
                     (const float *)weights[l], q, hs[l] * ws[l], 0, hs[l]);
        x = q;
    }
}

/* ------------------------------------------------------------------ colour (colour.py) */

/* colour.linear_to_srgb8_fast into RGBA codes: for n pixels of ch (3 or 4) float32 linear values
 * (v, contiguous), out[4i + c] = table[(uint16)(clip(v, 0, 1) · 65535 + 0.5)] for c < 3 and
 * alpha 255; the same float32 operations as the numpy code (a NaN gives code table[0]). */
void ls_srgb8_rgba(const float *v, i64 n, i64 ch, const uint8_t *table, uint8_t *out) {
    for (i64 i = 0; i < n; i++) {
        for (int c = 0; c < 3; c++) {
            float q = v[i * ch + c];
            q = q == q ? (q > 0.0f ? q : 0.0f) : 0.0f; /* np.clip, then NaN -> 0 as the cast */
            q = q < 1.0f ? q : 1.0f;
            q *= 65535.0f;
            q += 0.5f;
            out[4 * i + c] = table[(uint16_t)q];
        }
        out[4 * i + 3] = 255;
    }
}

/* ------------------------------------------------------------------ build checks (setup.py) */

int ls_isa(void) {
#if LS_AVX512
    return 2;
#elif defined(__AVX2__) && defined(__FMA__)
    return 1;
#else
    return 0;
#endif
}

int ls_cpu_avx2(void) {
#if (defined(__x86_64__) || defined(_M_X64)) && (defined(__GNUC__) || defined(__clang__))
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
           __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2");
#else
    return 0;
#endif
}

int ls_cpu_avx512(void) {
#if (defined(__x86_64__) || defined(_M_X64)) && (defined(__GNUC__) || defined(__clang__))
    __builtin_cpu_init();
    return ls_cpu_avx2() &&
           __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
           __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512dq") &&
           __builtin_cpu_supports("avx512vl");
#else
    return 0;
#endif
}

int ls_selftest(void) {
    /* 'over' of one texel, then the reduction of a 2 x 2 plane: known float32 answers. */
    float dst[4] = {0.5f, 0.25f, 0.125f, 0.5f}, src[4] = {0.25f, 0.125f, 0.0f, 0.5f};
    i64 ptr[2] = {(i64)(intptr_t)dst, (i64)(intptr_t)src}, st[6] = {1, 1, 1, 1, 1, 1};
    i64 shape[2] = {1, 1};
    ls_over(1, ptr, st, shape);
    float g[4] = {1.0f, 2.0f, 3.0f, 4.0f}, r[1], line[2];
    ls_reduce2(g, 0, 1, 2, 2, 4, 2, r, 1, 1, line);
    return dst[0] == 0.5f && dst[1] == 0.25f && dst[2] == 0.0625f && dst[3] == 0.75f &&
           r[0] == 5.625f;
}
