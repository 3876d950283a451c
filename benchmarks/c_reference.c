/*
 * Plain-C reference of the gearsweep fixed-step RK4 kernel with located switching crossings
 * (gearsweep/solvers/rk4_switching.py) for the reduced seed-000 mesh equation
 * (gearsweep/models/sbg_mesh.py) with one tangent vector:
 *
 *     λ'' + 2 ζ d3 λ' + κ(τ) d3 f(λ) = fm + A cos(ωτ),   κ(τ) = 1 + ε cos(ωτ),
 *     f(λ) = λ − b (λ > b), 0 (|λ| ≤ b), λ + b (λ < −b).
 *
 * Same algorithm, same floating-point operation order as the numba kernel, so that the two
 * agree to rounding (bit for bit when FMA contraction is off, see benchmarks/README.md):
 *
 *   - N steps per forcing period T = 2π/ω, h = T/N; κ and the force tabulated at the 2N+1
 *     half-step times of one period (no cos in the regular step);
 *   - each step tried as one RK4 step on the current branch (s0 = sign(λ−b), s1 = sign(λ+b);
 *     the field uses the branch, not the stage state); the tangent vector uses the same
 *     stages with the Jacobian on the same branch;
 *   - if g_i = λ ∓ b changes sign against s_i, the step is redone in sub-steps: Illinois
 *     regula falsi on θ for φ(θ) = g_i(RK4(y, θ)) (excitation evaluated with cos at the
 *     sub-step times; gtol = 1e-13·max(1, |y_i|), 100 iterations, bracket width 1e-15·h),
 *     an RK4 sub-step of θ lands on the surface, s_i flips, the remainder continues;
 *   - tangent renormalized every period; log of the norm summed over the analysed periods,
 *     LLE = sum / (periods·T); RMS of λ and λ' over every step of the analysed periods;
 *     Poincaré samples (λ, λ') at the period ends of the last 200 periods.
 *
 * Parameters are the sbg_mesh defaults with d3 = 0.634: ζ = 0.05, ε = 0.2, fm = 0.5,
 * A = 2.092, ω = 1; initial state λ = b + fm/d3, λ' = 0.
 *
 * Build:  gcc -O3 -march=native -o benchmarks/_build/c_reference benchmarks/c_reference.c -lm
 * Usage:  c_reference b steps_per_period transient periods [reps [v0 v1]]
 *   reps    repetitions of the whole point; the reported time is the minimum (default 5)
 *   v0 v1   tangent start vector; default = first column of
 *           gearsweep.solvers.point.initial_tangents(2, 1) = (-0.8944271909999157,
 *           -0.4472135954999579) (QR of I + 0.5·ones + 0.25·tril(ones, -1))
 * Output: one line of key=value pairs (lle, lambda, lambda_dot, crossings, status, rms_lambda,
 *         rms_lambda_dot, n_poincare, steps, ms_per_point, ns_per_step, reps).
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define MAX_POINCARE 200
#define MAX_SWITCHES 64
#define RUNAWAY_LIMIT 1e8

enum { OK = 0, NONFINITE = 1, RUNAWAY = 2, SWITCH_LIMIT = 3 };

typedef struct {
    double zeta, d3, b, fm, omega, omega_f, eps, phi_k, amp, phi_f;
} Params;

typedef struct {
    int status;
    double y[2], v[2];
    double lle;
    double rms[2];
    long n_events;
    int n_poincare;
    double poincare[MAX_POINCARE][2];
    long periods_done;
} Result;

/* κ(τ) and the force, as sbg_mesh.excitation (one stiffness and one force harmonic). */
static inline void excitation(double tau, const Params *p, double *e)
{
    double kappa = 1.0;
    kappa += p->eps * cos(p->omega * tau + p->phi_k);
    double force = p->fm;
    force += p->amp * cos(p->omega_f * tau + p->phi_f);
    e[0] = kappa;
    e[1] = force;
}

/* Field and tangent field on the branch s: dy = f(y), dv = J(y) v. */
static inline void field(const double *y, const double *v, const double *e, const Params *p,
                         const double *s, double *dy, double *dv, int k)
{
    double f, df;
    if (s[0] > 0.0) {
        f = y[0] - p->b;
        df = 1.0;
    } else if (s[1] < 0.0) {
        f = y[0] + p->b;
        df = 1.0;
    } else {
        f = 0.0;
        df = 0.0;
    }
    const double d3 = p->d3;
    dy[0] = y[1];
    dy[1] = e[1] - 2.0 * p->zeta * d3 * y[1] - e[0] * d3 * f;
    if (k) {
        /* J = [[0, 1], [-κ d3 f', -2 ζ d3]] */
        const double j10 = -e[0] * d3 * df;
        const double j11 = -2.0 * p->zeta * d3;
        dv[0] = v[1];
        dv[1] = j10 * v[0] + j11 * v[1];
    }
}

/* One classical RK4 step of size h; e1, e2, e3 excitation at start, middle, end. */
static inline void rk4(const double *y, const double *v, double h, const double *e1,
                       const double *e2, const double *e3, const Params *p, const double *s,
                       double *yout, double *vout, int k)
{
    double k1[2], k2[2], k3[2], k4[2], l1[2], l2[2], l3[2], l4[2], yt[2], vt[2];
    const double hh = 0.5 * h;
    field(y, v, e1, p, s, k1, l1, k);
    for (int i = 0; i < 2; i++) {
        yt[i] = y[i] + hh * k1[i];
        if (k) vt[i] = v[i] + hh * l1[i];
    }
    field(yt, vt, e2, p, s, k2, l2, k);
    for (int i = 0; i < 2; i++) {
        yt[i] = y[i] + hh * k2[i];
        if (k) vt[i] = v[i] + hh * l2[i];
    }
    field(yt, vt, e2, p, s, k3, l3, k);
    for (int i = 0; i < 2; i++) {
        yt[i] = y[i] + h * k3[i];
        if (k) vt[i] = v[i] + h * l3[i];
    }
    field(yt, vt, e3, p, s, k4, l4, k);
    const double h6 = h / 6.0;
    for (int i = 0; i < 2; i++) {
        yout[i] = y[i] + h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        if (k) vout[i] = v[i] + h6 * (l1[i] + 2.0 * (l2[i] + l3[i]) + l4[i]);
    }
}

static inline void switching(const double *y, const Params *p, double *g)
{
    g[0] = y[0] - p->b;
    g[1] = y[0] + p->b;
}

static inline int crossed_any(const double *g, const double *s)
{
    for (int i = 0; i < 2; i++)
        if ((g[i] >= 0.0) != (s[i] > 0.0)) return 1;
    return 0;
}

/* Advance (y, v) by h from tau0 through every crossing; returns crossings, -1 past limit. */
static int substeps(double *y, double *v, double tau0, double h, const Params *p, double *s)
{
    double ew0[2], ew1[2], ew2[2], ynew[2], vnew[2], g[2], ge[2], gend[2];
    int crossed[2];
    double off = 0.0;
    int events = 0;
    for (;;) {
        const double rem = h - off;
        excitation(tau0 + off, p, ew0);
        excitation(tau0 + off + 0.5 * rem, p, ew1);
        excitation(tau0 + off + rem, p, ew2);
        rk4(y, v, rem, ew0, ew1, ew2, p, s, ynew, vnew, 1);
        switching(ynew, p, ge);
        if (!crossed_any(ge, s)) {
            y[0] = ynew[0];
            y[1] = ynew[1];
            v[0] = vnew[0];
            v[1] = vnew[1];
            return events;
        }
        /* Earliest crossing over [0, rem]: Illinois regula falsi on each crossing surface. */
        switching(y, p, g);
        double scale = 1.0;
        for (int i = 0; i < 2; i++) scale = fabs(y[i]) > scale ? fabs(y[i]) : scale;
        const double gtol = 1e-13 * scale;
        for (int i = 0; i < 2; i++) {
            gend[i] = ge[i];
            crossed[i] = (ge[i] >= 0.0) != (s[i] > 0.0);
        }
        double theta_min = rem;
        int i_min = -1;
        for (int i = 0; i < 2; i++) {
            if (!crossed[i]) continue;
            double a = 0.0, fa = g[i];
            if ((fa >= 0.0) != (s[i] > 0.0)) fa = s[i] * 1e-300; /* start on the surface */
            double bb = rem, fb = gend[i];
            int side = 0;
            double c = bb;
            for (int it = 0; it < 100; it++) {
                c = (fa * bb - fb * a) / (fa - fb);
                if (!(c > a && c < bb)) c = 0.5 * (a + bb);
                excitation(tau0 + off + 0.5 * c, p, ew1);
                excitation(tau0 + off + c, p, ew2);
                rk4(y, v, c, ew0, ew1, ew2, p, s, ynew, vnew, 0);
                switching(ynew, p, ge);
                const double fc = ge[i];
                if (fabs(fc) <= gtol || bb - a <= 1e-15 * h) break;
                if ((fc >= 0.0) == (fb >= 0.0)) {
                    bb = c;
                    fb = fc;
                    if (side == -1) fa *= 0.5;
                    side = -1;
                } else {
                    a = c;
                    fa = fc;
                    if (side == 1) fb *= 0.5;
                    side = 1;
                }
            }
            if (c < theta_min || i_min < 0) {
                theta_min = c;
                i_min = i;
            }
        }
        /* Land on the earliest surface with the tangent vector, then switch branch. */
        excitation(tau0 + off + 0.5 * theta_min, p, ew1);
        excitation(tau0 + off + theta_min, p, ew2);
        rk4(y, v, theta_min, ew0, ew1, ew2, p, s, ynew, vnew, 1);
        y[0] = ynew[0];
        y[1] = ynew[1];
        v[0] = vnew[0];
        v[1] = vnew[1];
        switching(y, p, ge);
        s[i_min] = -s[i_min];
        for (int i = 0; i < 2; i++)
            if (i != i_min && crossed[i])
                if ((ge[i] >= 0.0) != (s[i] > 0.0) || fabs(ge[i]) <= gtol) s[i] = -s[i];
        events++;
        if (events > MAX_SWITCHES) return -1;
        off += theta_min;
        if (off >= h) return events;
    }
}

static void integrate_point(const double *y0, const double *v0, const Params *p, int n,
                            long transient, long periods, Result *res)
{
    const double period = 2.0 * 3.141592653589793 / p->omega;
    const double h = period / n;
    double *table = malloc(sizeof(double) * 2 * (2 * (size_t)n + 1));
    for (int j = 0; j < 2 * n + 1; j++) excitation(0.5 * h * j, p, table + 2 * j);

    double y[2] = {y0[0], y0[1]}, v[2] = {v0[0], v0[1]}, s[2], g[2], ge[2];
    double ynew[2], vnew[2], rms[2] = {0.0, 0.0}, lsum = 0.0;
    switching(y, p, g);
    for (int i = 0; i < 2; i++) s[i] = g[i] >= 0.0 ? 1.0 : -1.0;

    const long total = transient + periods;
    const long first_sample = total - (periods < MAX_POINCARE ? periods : MAX_POINCARE);
    int n_poincare = 0, status = OK;
    long n_events = 0, per = 0;
    while (per < total) {
        const int analysed = per >= transient;
        for (int j = 0; j < n; j++) {
            const double *e = table + 4 * j;
            rk4(y, v, h, e, e + 2, e + 4, p, s, ynew, vnew, 1);
            switching(ynew, p, ge);
            if (crossed_any(ge, s)) {
                const int ev = substeps(y, v, j * h, h, p, s);
                if (ev < 0) {
                    status = SWITCH_LIMIT;
                    break;
                }
                n_events += ev;
            } else {
                y[0] = ynew[0];
                y[1] = ynew[1];
                v[0] = vnew[0];
                v[1] = vnew[1];
            }
            if (analysed) {
                rms[0] += y[0] * y[0];
                rms[1] += y[1] * y[1];
            }
        }
        if (status != OK) break;
        for (int i = 0; i < 2; i++) {
            if (!isfinite(y[i]))
                status = NONFINITE;
            else if (fabs(y[i]) > RUNAWAY_LIMIT)
                status = RUNAWAY;
        }
        if (status != OK) break;
        if (per >= first_sample) {
            res->poincare[n_poincare][0] = y[0];
            res->poincare[n_poincare][1] = y[1];
            n_poincare++;
        }
        double norm = 0.0;
        norm += v[0] * v[0];
        norm += v[1] * v[1];
        norm = sqrt(norm);
        if (!(norm > 0.0 && isfinite(norm))) {
            status = NONFINITE;
            break;
        }
        v[0] /= norm;
        v[1] /= norm;
        if (analysed) lsum += log(norm);
        per++;
    }
    free(table);
    res->status = status;
    res->y[0] = y[0];
    res->y[1] = y[1];
    res->v[0] = v[0];
    res->v[1] = v[1];
    res->lle = status == OK ? lsum / (periods * period) : NAN;
    res->rms[0] = sqrt(rms[0] / (periods * n));
    res->rms[1] = sqrt(rms[1] / (periods * n));
    res->n_events = n_events;
    res->n_poincare = n_poincare;
    res->periods_done = per;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* read through a volatile so that the compiler cannot merge the repetitions */
static volatile double backlash_in;
static Result result;

int main(int argc, char **argv)
{
    if (argc != 5 && argc != 6 && argc != 8) {
        fprintf(stderr, "usage: %s b steps_per_period transient periods [reps [v0 v1]]\n",
                argv[0]);
        return 2;
    }
    backlash_in = atof(argv[1]);
    const int n = atoi(argv[2]);
    const long transient = atol(argv[3]);
    const long periods = atol(argv[4]);
    const int reps = argc >= 6 ? atoi(argv[5]) : 5;
    /* first column of gearsweep.solvers.point.initial_tangents(2, 1) */
    double v0[2] = {-0.8944271909999157, -0.4472135954999579};
    if (argc == 8) {
        v0[0] = atof(argv[6]);
        v0[1] = atof(argv[7]);
    }
    if (n < 1 || transient < 0 || periods < 1 || reps < 1) {
        fprintf(stderr, "bad arguments\n");
        return 2;
    }
    double best = INFINITY;
    for (int r = 0; r < reps; r++) {
        const double t0 = now_s();
        Params p = {.zeta = 0.05, .d3 = 0.634, .b = backlash_in, .fm = 0.5, .omega = 1.0,
                    .omega_f = 1.0, .eps = 0.2, .phi_k = 0.0, .amp = 2.092, .phi_f = 0.0};
        const double y0[2] = {p.b + p.fm / p.d3, 0.0};
        integrate_point(y0, v0, &p, n, transient, periods, &result);
        const double dt = now_s() - t0;
        if (dt < best) best = dt;
    }
    const double steps = (double)(transient + periods) * n;
    printf("lle=%.17g lambda=%.17g lambda_dot=%.17g crossings=%ld status=%d "
           "rms_lambda=%.17g rms_lambda_dot=%.17g n_poincare=%d steps=%.0f "
           "ms_per_point=%.6f ns_per_step=%.4f reps=%d\n",
           result.lle, result.y[0], result.y[1], result.n_events, result.status,
           result.rms[0], result.rms[1], result.n_poincare, steps, best * 1e3,
           best * 1e9 / steps, reps);
    return result.status == OK ? 0 : 1;
}
