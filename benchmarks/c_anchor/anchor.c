/*
 * A hand-written C loop of fosmc's Case 2 run: the C anchor of issue #23.
 *
 * Plant:      the 3-DOF PUMA 560 of Armstrong, Khatib & Burdick (1986), wrist locked
 *             (AKB Table A1 inertia at q4 = q5 = 0, Table A3 gravity, rotor inertias),
 *             M q'' + C(q, q') q' + G(q) + B q' + Tc sign(q') = tau + tau_f + tau_d,
 *             integrated by classical RK4 at dt with tau held (zero-order hold).
 * Velocity:   C(q, q') q' from the Christoffel symbols of M, written here by hand as
 *             Mdot q' - 1/2 [q'^T (dM/dq_i) q']_i, with the partial derivatives of M taken
 *             by hand (M depends on q2, q3 only). fosmc generates its terms with sympy
 *             (tools/generate_puma560_akb.py); nothing of that is used here.
 * Solve:      3x3 SPD solve by the adjugate with one step of iterative refinement.
 * Scenario:   Section 5 of Ahmed, Azar & Tounsi (2022): q_d,i = A_i cos(w t + phi_i) + b_i,
 *             tau_f + tau_d of Section 5 scaled by [kf, kd].
 * Controller: AFoFxNTSM, eqs. (9), (32)-(34) of the paper, every `ratio` plant steps:
 *               s   = e' + d1 sig^b1(e) + d2 sig^b2(e) + d3 I^(1-a) e
 *               tau = h^ + M^ (q''_d - { (d1 K(e) + d2 b2 |e|^(b2-1)) e' + d3 D^a e
 *                       + (l1 + l2 |q| + l3 |q'|^2) sign(s) + d4 sig^z1(s) + d5 sig^z2(s)
 *                       + d6 D^a1 sign(s) })
 *               dl/dt = gamma |s| [1, |q|, |q'|^2] while |s| > omega (forward Euler)
 *             with K(e) = b1 max(|e|, guard)^(b1-1) and the nominal model = the plant
 *             without tau_f, tau_d.
 * Operators:  the sum-of-exponentials (SOE) streaming operators of Jiang et al. (CiCP 2017):
 *             for a Riemann-Liouville derivative of order 0 < a < 1, the L1 scheme with its
 *             history split into P exponentials, plus the RL term x(0) t^-a / Gamma(1-a)
 *             (first output at t = h); for an integral of order mu, the product-trapezoid
 *             rule with the same split. Only the SOE kernel t^-beta ~ sum w_k e^(-s_k t)
 *             (poles s_k, weights w_k) comes from fosmc; every recurrence coefficient is
 *             computed here from them.
 *
 * No state is global; the function allocates nothing. See benchmarks/bench_c_anchor.py.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#define MAXP 256
#define NJ 3

/* status codes, as fosmc.sim._template */
enum { ST_OK = 0, ST_NONFINITE = 1, ST_Q_BOUND = 2, ST_TAU_BOUND = 3, ST_SINGULAR = 10,
       ST_BAD_P = 11 };

/* gains, in the order bench_c_anchor.GAIN_NAMES passes them */
enum { G_D1, G_D2, G_D3, G_D4, G_D5, G_D6, G_B1, G_B2, G_Z1, G_Z2, G_GAMMA1, G_GAMMA2,
       G_GAMMA3, G_OMEGA, G_GUARD, G_CDT, G_SIZE };

/* the plant parameter vector: I1..I23, Im1..Im3, g1..g5, B1..B3, Tc1..Tc3 */
enum { P_I = 0, P_IM = 23, P_G = 26, P_B = 31, P_TC = 34 };

/* A finiteness test on the bits, so that it survives -ffast-math (-ffinite-math-only). */
static inline int finite_bits(double x)
{
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    return (u & 0x7ff0000000000000ULL) != 0x7ff0000000000000ULL;
}

/* ---- the SOE operator ------------------------------------------------------------------ */

typedef struct {
    int P;
    int rl;        /* 1: RL derivative, the jump x(0) enters the history at t = 0 */
    double c0, c1; /* local term: c0 x_n + c1 x_{n-1} */
    double start;  /* first output per unit x(0) */
    double decay[MAXP], a[MAXP], b[MAXP], w[MAXP];
} Soe;

typedef struct {
    long n;     /* samples seen */
    double xp;  /* x_{n-1} */
    double U[MAXP];
} SoeChannel;

/* (1 - e^-z) / z */
static double phi0(double z) { return z > 0.0 ? -expm1(-z) / z : 1.0; }

/* int_0^1 e^{-z r} (1 - r) dr = (z - 1 + e^-z) / z^2 */
static double phi_a(double z)
{
    if (z < 0.05)
        return 0.5 + z * (-1.0 / 6 + z * (1.0 / 24 + z * (-1.0 / 120 + z * (1.0 / 720 - z / 5040))));
    return (z + expm1(-z)) / (z * z);
}

/* int_0^1 e^{-z r} r dr = (1 - e^-z - z e^-z) / z^2 */
static double phi_b(double z)
{
    if (z < 0.05)
        return 0.5 + z * (-1.0 / 3 + z * (1.0 / 8 + z * (-1.0 / 30 + z * (1.0 / 144 - z / 840))));
    return (-expm1(-z) - z * exp(-z)) / (z * z);
}

/*
 * The operator of order `order` (0 < order < 1: RL derivative, first output the RL term at
 * t = h; -1 <= order < 0: integral of order -order) at step h, from the SOE kernel of
 * t^-beta (beta = order for a derivative, 1 + order for an integral): poles s[P], weights
 * w[P].
 *
 * Derivative (L1): D^a x(t_n) ~ (x_n - x_{n-1}) / (Gamma(2-a) h^a) + sum_k w_k U_k / Gamma(1-a),
 *   U_k(t_{n+1}) = e^{-s_k h} U_k(t_n) + e^{-s_k h} phi0(s_k h) (x_n - x_{n-1}).
 * Integral (product trapezoid): I^mu x(t_n) ~ h^mu (x_n + mu x_{n-1}) / Gamma(mu + 2)
 *   + sum_k w_k U_k / Gamma(mu), U_k <- e^{-z} U_k + h e^{-z} (phi_a(z) x_n + phi_b(z) x_{n-1}).
 */
static int soe_init(Soe *op, double order, double h, int P, const double *s, const double *w)
{
    if (P < 1 || P > MAXP)
        return 0;
    op->P = P;
    if (order > 0.0) {
        double rg1 = 1.0 / tgamma(1.0 - order);
        op->rl = 1;
        op->c0 = pow(h, -order) / tgamma(2.0 - order);
        op->c1 = -op->c0;
        op->start = rg1 * pow(h, -order);
        for (int k = 0; k < P; k++) {
            double z = s[k] * h, d = exp(-z);
            op->decay[k] = d;
            op->a[k] = d * phi0(z);
            op->b[k] = -op->a[k];
            op->w[k] = w[k] * rg1;
        }
    } else {
        double mu = -order;
        op->rl = 0;
        op->c0 = pow(h, mu) / tgamma(mu + 2.0);
        op->c1 = mu * op->c0;
        op->start = 0.0; /* I^mu x(0) = 0 */
        for (int k = 0; k < P; k++) {
            double z = s[k] * h, d = exp(-z);
            op->decay[k] = d;
            op->a[k] = h * d * phi_a(z);
            op->b[k] = h * d * phi_b(z);
            op->w[k] = w[k] / tgamma(mu);
        }
    }
    return 1;
}

/* One sample x_n in, the operator's value at t_n out. */
static inline double soe_tick(const Soe *restrict op, SoeChannel *restrict ch, double x)
{
    const int P = op->P;
    double *restrict U = ch->U;
    double y;
    if (ch->n == 0) { /* t = 0: U_k = 0 and x_{-1} = 0 */
        y = op->start * x;
        double jump = op->rl ? x : 0.0; /* the jump from 0 to x(0) at t = 0 */
        for (int k = 0; k < P; k++)
            U[k] = op->decay[k] * jump;
    } else {
        double xp = ch->xp;
        y = op->c0 * x + op->c1 * xp;
        for (int k = 0; k < P; k++) {
            double u = U[k];
            y += op->w[k] * u;
            U[k] = op->decay[k] * u + op->a[k] * x + op->b[k] * xp;
        }
    }
    ch->xp = x;
    ch->n++;
    return y;
}

/* ---- the AKB PUMA 560 -------------------------------------------------------------------- */

typedef struct { double s2, c2, s3, c3, s23, c23; } Trig;

static inline Trig trig(const double *q)
{
    Trig t;
    t.s2 = sin(q[1]);
    t.c2 = cos(q[1]);
    t.s3 = sin(q[2]);
    t.c3 = cos(q[2]);
    t.s23 = t.s2 * t.c3 + t.c2 * t.s3;
    t.c23 = t.c2 * t.c3 - t.s2 * t.s3;
    return t;
}

/*
 * M (entries m[0..5] = a11 a12 a13 a22 a23 a33) and h = C q' q' + G + B q' + Tc sign(q').
 *
 * a11 = Im1 + I1 + I3 c2^2 + A s23^2 + Bc s23 c23 + I11 s2 c2 + 2 E c2 s23 + 2 I12 c2 c23,
 *       A = I7 + I21 + 2 I15, Bc = I10 + 2 I22, E = I5 + I16;
 * a12 = I4 s2 + I9 c2 + F c23 + I13 s23,  a13 = F c23 + I13 s23,  F = I8 - I18;
 * a22 = Im2 + I2 + I6 + 2 (E s3 + I12 c3 + I15),  a23 = E s3 + I12 c3 + I6 + 2 I15,
 * a33 = Im3 + I6 + 2 I15;
 * G1 = 0, G3 = (g2 + g5) s23 + g4 c23, G2 = g1 c2 + g3 s2 + G3.
 */
#define I(k) p[P_I + (k) - 1] /* I1 .. I23: AKB's numbering */
#define g(k) p[P_G + (k) - 1] /* g1 .. g5 */
static inline void akb(const double *restrict p, const double *restrict q,
                       const double *restrict qd, double *restrict m, double *restrict h)
{
    Trig t = trig(q);
    double A = I(7) + I(21) + 2.0 * I(15), Bc = I(10) + 2.0 * I(22), E = I(5) + I(16);
    double F = I(8) - I(18);
    double ss = t.s23 * t.s23, sc = t.s23 * t.c23, cc = t.c23 * t.c23;
    m[0] = p[P_IM] + I(1) + I(3) * t.c2 * t.c2 + A * ss + Bc * sc + I(11) * t.s2 * t.c2
           + 2.0 * E * t.c2 * t.s23 + 2.0 * I(12) * t.c2 * t.c23;
    m[2] = F * t.c23 + I(13) * t.s23;
    m[1] = I(4) * t.s2 + I(9) * t.c2 + m[2];
    m[3] = p[P_IM + 1] + I(2) + I(6) + 2.0 * (E * t.s3 + I(12) * t.c3 + I(15));
    m[4] = E * t.s3 + I(12) * t.c3 + I(6) + 2.0 * I(15);
    m[5] = p[P_IM + 2] + I(6) + 2.0 * I(15);

    /* C(q, q') q' = Mdot q' - 1/2 [q'^T (dM/dq_i) q']_i (Christoffel symbols of the first kind),
     * with dM/dq1 = 0. dM/dq2 (d2_*) and dM/dq3 (d3_*); d/dq2 of a22, a23, a33 and d/dq3 of
     * a33 are 0. */
    double c2s2 = t.c2 * t.c2 - t.s2 * t.s2, cs2 = 2.0 * t.s2 * t.c2;
    double c2s23 = cc - ss, cs23 = 2.0 * sc;
    double d13 = -F * t.s23 + I(13) * t.c23; /* d a13/dq2 = d a13/dq3 = d a12/dq3 */
    double d3_11 = A * cs23 + Bc * c2s23 + 2.0 * E * t.c2 * t.c23 - 2.0 * I(12) * t.c2 * t.s23;
    double d2_11 = -I(3) * cs2 + A * cs23 + Bc * c2s23 + I(11) * c2s2
                   + 2.0 * E * (t.c2 * t.c23 - t.s2 * t.s23)
                   - 2.0 * I(12) * (t.s2 * t.c23 + t.c2 * t.s23);
    double d2_12 = I(4) * t.c2 - I(9) * t.s2 + d13;
    double d3_22 = 2.0 * (E * t.c3 - I(12) * t.s3);
    double d3_23 = 0.5 * d3_22;

    double v1 = qd[0], v2 = qd[1], v3 = qd[2];
    /* Mdot = dM/dq2 v2 + dM/dq3 v3 */
    double md11 = d2_11 * v2 + d3_11 * v3;
    double md12 = d2_12 * v2 + d13 * v3;
    double md13 = d13 * (v2 + v3);
    double md22 = d3_22 * v3, md23 = d3_23 * v3;
    /* q'^T (dM/dq_i) q' for i = 2, 3 */
    double k2 = d2_11 * v1 * v1 + 2.0 * (d2_12 * v1 * v2 + d13 * v1 * v3);
    double k3 = d3_11 * v1 * v1 + 2.0 * d13 * v1 * (v2 + v3) + d3_22 * v2 * v2
                + 2.0 * d3_23 * v2 * v3;
    double G3 = (g(2) + g(5)) * t.s23 + g(4) * t.c23;
    double G2 = g(1) * t.c2 + g(3) * t.s2 + G3;
    h[0] = md11 * v1 + md12 * v2 + md13 * v3;
    h[1] = md12 * v1 + md22 * v2 + md23 * v3 - 0.5 * k2 + G2;
    h[2] = md13 * v1 + md23 * v2 - 0.5 * k3 + G3;
    for (int i = 0; i < NJ; i++) {
        double v = qd[i];
        h[i] += p[P_B + i] * v + p[P_TC + i] * (v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0));
    }
}

#undef I
#undef g

/* Solve M x = b (M SPD, entries as in akb) by the adjugate, plus one refinement step. */
static inline int solve3(const double *m, const double *b, double *x)
{
    double a = m[0], p = m[1], r = m[2], d = m[3], e = m[4], f = m[5];
    double c00 = d * f - e * e, c01 = r * e - p * f, c02 = p * e - r * d;
    double c11 = a * f - r * r, c12 = p * r - a * e, c22 = a * d - p * p;
    double det = a * c00 + p * c01 + r * c02;
    if (!(a > 0.0 && c22 > 0.0 && det > 1e-6 * a * d * f)) { /* Sylvester, Hadamard ratio */
        x[0] = x[1] = x[2] = 0.0;
        return 0;
    }
    double inv = 1.0 / det;
    double x0 = (c00 * b[0] + c01 * b[1] + c02 * b[2]) * inv;
    double x1 = (c01 * b[0] + c11 * b[1] + c12 * b[2]) * inv;
    double x2 = (c02 * b[0] + c12 * b[1] + c22 * b[2]) * inv;
    double r0 = b[0] - (a * x0 + p * x1 + r * x2);
    double r1 = b[1] - (p * x0 + d * x1 + e * x2);
    double r2 = b[2] - (r * x0 + e * x1 + f * x2);
    x[0] = x0 + (c00 * r0 + c01 * r1 + c02 * r2) * inv;
    x[1] = x1 + (c01 * r0 + c11 * r1 + c12 * r2) * inv;
    x[2] = x2 + (c02 * r0 + c12 * r1 + c22 * r2) * inv;
    return 1;
}

/* ---- the scenario ------------------------------------------------------------------------- */

/* q_d,i = A_i cos(w t + phi_i) + b_i; ref = [w, A(3), phi(3), b(3)] */
static inline void reference(double t, const double *ref, double *qr, double *qdr, double *qddr)
{
    double w = ref[0];
    for (int i = 0; i < NJ; i++) {
        double a = ref[1 + i], ph = ref[1 + NJ + i], b = ref[1 + 2 * NJ + i];
        double c = cos(w * t + ph), s = sin(w * t + ph);
        qr[i] = a * c + b;
        qdr[i] = -a * w * s;
        qddr[i] = -a * w * w * c;
    }
}

/* tau_f + tau_d of Section 5, scaled by ext = [kf, kd] */
static inline void external(const double *q, const double *qd, const double *ext, double *out)
{
    double kf = ext[0], kd = ext[1];
    out[0] = kf * (0.5 * qd[0] + sin(3.0 * q[0])) + kd * 20.5 * sin(qd[0]);
    out[1] = kf * (1.3 * qd[1] - 1.8 * sin(2.0 * q[1])) + kd * 21.1 * sin(qd[1]);
    out[2] = kf * (-1.8 * qd[2] - 2.0 * sin(q[2])) + kd * 10.15 * sin(qd[2]);
}

/* q'' of the true plant under tau + tau_f + tau_d */
static inline int accel(const double *p, const double *ext, const double *q, const double *qd,
                        const double *tau, double *qdd)
{
    double m[6], h[3], f[3];
    external(q, qd, ext, f);
    akb(p, q, qd, m, h);
    for (int i = 0; i < NJ; i++)
        f[i] += tau[i] - h[i];
    return solve3(m, f, qdd);
}

/* ---- the law ------------------------------------------------------------------------------ */

typedef struct {
    const double *g;
    Soe ops[3]; /* I^(1-a) e, D^a e, D^a1 sign(s) */
    SoeChannel ch[3][NJ];
    double l[3];   /* adaptive estimates l1..l3 */
    double cdt;    /* control period: the Euler step of (34) */
} Law;

/* One control tick at the measured (q, q'): tau and s out; the nominal model mn, hn. */
static inline void law_tick(Law *restrict L, const double *restrict q, const double *restrict qd,
                            const double *restrict qr, const double *restrict qdr,
                            const double *restrict qddr, const double *restrict mn,
                            const double *restrict hn, double *restrict tau, double *restrict s)
{
    const double *g = L->g;
    double d1 = g[G_D1], d2 = g[G_D2], d3 = g[G_D3], d4 = g[G_D4], d5 = g[G_D5], d6 = g[G_D6];
    double b1 = g[G_B1], b2 = g[G_B2], z1 = g[G_Z1], z2 = g[G_Z2], guard = g[G_GUARD];
    double e[NJ], ed[NJ], br[NJ], sg[NJ], u[NJ];
    double nq = 0.0, nqd2 = 0.0, ns = 0.0;
    for (int i = 0; i < NJ; i++) {
        e[i] = q[i] - qr[i];
        ed[i] = qd[i] - qdr[i];
        nq += q[i] * q[i];
        nqd2 += qd[i] * qd[i];
    }
    nq = sqrt(nq);
    double bound = L->l[0] + L->l[1] * nq + L->l[2] * nqd2;
    for (int i = 0; i < NJ; i++) {
        double fi = soe_tick(&L->ops[0], &L->ch[0][i], e[i]); /* I^(1-a) e = D^(a-1) e */
        double fd = soe_tick(&L->ops[1], &L->ch[1][i], e[i]); /* D^a e */
        double ae = fabs(e[i]), p1 = 0.0, p2 = 0.0, k1 = 0.0, k2 = 0.0;
        if (ae > 0.0) {
            double le = log(ae);
            p1 = exp(b1 * le); /* |e|^b1 */
            p2 = exp(b2 * le); /* |e|^b2 */
            k2 = b2 * p2 / ae; /* b2 |e|^(b2-1) */
            k1 = b1 * (ae >= guard ? p1 / ae : exp((b1 - 1.0) * log(guard))); /* K(e) */
        }
        double sgn_e = e[i] > 0.0 ? 1.0 : -1.0;
        s[i] = ed[i] + sgn_e * (d1 * p1 + d2 * p2) + d3 * fi; /* (9) */
        ns += s[i] * s[i];
        br[i] = (d1 * k1 + d2 * k2) * ed[i] + d3 * fd;
        sg[i] = s[i] > 0.0 ? 1.0 : (s[i] < 0.0 ? -1.0 : 0.0);
    }
    ns = sqrt(ns);
    for (int i = 0; i < NJ; i++) {
        double fs = d6 != 0.0 ? soe_tick(&L->ops[2], &L->ch[2][i], sg[i]) : 0.0; /* D^a1 sign(s) */
        double as = fabs(s[i]), reach = 0.0;
        if (as > 0.0) {
            double ls = log(as);
            reach = d4 * exp(z1 * ls) + d5 * exp(z2 * ls);
        }
        br[i] += (bound + reach) * sg[i] + d6 * fs;
        u[i] = qddr[i] - br[i];
    }
    /* tau = h^ + M^ u */
    tau[0] = hn[0] + mn[0] * u[0] + mn[1] * u[1] + mn[2] * u[2];
    tau[1] = hn[1] + mn[1] * u[0] + mn[3] * u[1] + mn[4] * u[2];
    tau[2] = hn[2] + mn[2] * u[0] + mn[4] * u[1] + mn[5] * u[2];
    if (ns > g[G_OMEGA]) { /* (34), dead zone |s| <= omega */
        L->l[0] += L->cdt * g[G_GAMMA1] * ns;
        L->l[1] += L->cdt * g[G_GAMMA2] * ns * nq;
        L->l[2] += L->cdt * g[G_GAMMA3] * ns * nqd2;
    }
}

/* ---- the closed loop ----------------------------------------------------------------------- */

/*
 * Simulate n_steps plant steps of dt, the law every `ratio` steps (its period ratio * dt).
 *
 * plant, nominal: the parameter vectors (37) of the true plant and the controller's model;
 * ref (10), ext (2): the scenario; q0, qd0 (3): initial state; tau_max (3): saturation;
 * q_bound, tau_bound: divergence bounds on |q - q_d| and |tau|;
 * gains (G_SIZE): as the enum above; orders (3): of the three operators, P (3) their numbers
 * of exponentials, poles and weights their kernels, concatenated; l0 (3): l^(0).
 * Out, each (n_steps + 1) rows: T, Q, QD, QR, TAU, S (3 columns), A (3 columns).
 * Returns a status (ST_*) and the last step recorded in *k_out.
 */
int anchor_run(const double *plant, const double *nominal, const double *ref, const double *ext,
               const double *q0, const double *qd0, double dt, long ratio, long n_steps,
               const double *tau_max, double q_bound, double tau_bound, const double *gains,
               const double *orders, const long *P, const double *poles,
               const double *weights, const double *l0, double *T, double *Q, double *QD,
               double *QR, double *TAU, double *S, double *A, long *k_out)
{
    Law L;
    L.g = gains;
    L.cdt = gains[G_CDT]; /* the control period, ratio * dt */
    long off = 0;
    for (int j = 0; j < 3; j++) {
        if (!soe_init(&L.ops[j], orders[j], L.cdt, (int)P[j], poles + off, weights + off))
            return *k_out = 0, ST_BAD_P;
        off += P[j];
        for (int i = 0; i < NJ; i++)
            L.ch[j][i].n = 0, L.ch[j][i].xp = 0.0;
    }
    for (int j = 0; j < 3; j++)
        L.l[j] = l0[j];

    double q[NJ], qd[NJ], tau[NJ] = {0.0, 0.0, 0.0}, s[NJ] = {0.0, 0.0, 0.0};
    double qr[NJ], qdr[NJ], qddr[NJ], mn[6], hn[3], cmd[NJ];
    for (int i = 0; i < NJ; i++)
        q[i] = q0[i], qd[i] = qd0[i];
    long wait = 0;
    for (long k = 0; k <= n_steps; k++) {
        double t = k * dt;
        reference(t, ref, qr, qdr, qddr);
        if (--wait < 0 && k < n_steps) {
            wait = ratio - 1;
            akb(nominal, q, qd, mn, hn); /* ideal sensor: the state itself */
            law_tick(&L, q, qd, qr, qdr, qddr, mn, hn, cmd, s);
            for (int i = 0; i < NJ; i++)
                tau[i] = cmd[i] > tau_max[i] ? tau_max[i]
                                             : (cmd[i] < -tau_max[i] ? -tau_max[i] : cmd[i]);
        }
        T[k] = t;
        for (int i = 0; i < NJ; i++) {
            long r = k * NJ + i;
            Q[r] = q[i], QD[r] = qd[i], QR[r] = qr[i], TAU[r] = tau[i], S[r] = s[i];
        }
        for (int i = 0; i < NJ; i++) {
            if (!(finite_bits(q[i]) && finite_bits(qd[i]) && finite_bits(tau[i])))
                return *k_out = k, ST_NONFINITE;
            if (fabs(q[i] - qr[i]) > q_bound)
                return *k_out = k, ST_Q_BOUND;
            if (fabs(tau[i]) > tau_bound)
                return *k_out = k, ST_TAU_BOUND;
        }
        for (int j = 0; j < 3; j++)
            A[k * 3 + j] = L.l[j];
        if (k == n_steps)
            break;
        /* RK4, tau held; tau_f + tau_d do not read t */
        double k1q[NJ], k1v[NJ], k2q[NJ], k2v[NJ], k3q[NJ], k3v[NJ], k4q[NJ], k4v[NJ];
        double qt[NJ], qdt[NJ];
        int ok = accel(plant, ext, q, qd, tau, k1v);
        for (int i = 0; i < NJ; i++) {
            k1q[i] = qd[i];
            qt[i] = q[i] + 0.5 * dt * k1q[i];
            qdt[i] = qd[i] + 0.5 * dt * k1v[i];
        }
        ok &= accel(plant, ext, qt, qdt, tau, k2v);
        for (int i = 0; i < NJ; i++) {
            k2q[i] = qdt[i];
            qt[i] = q[i] + 0.5 * dt * k2q[i];
            qdt[i] = qd[i] + 0.5 * dt * k2v[i];
        }
        ok &= accel(plant, ext, qt, qdt, tau, k3v);
        for (int i = 0; i < NJ; i++) {
            k3q[i] = qdt[i];
            qt[i] = q[i] + dt * k3q[i];
            qdt[i] = qd[i] + dt * k3v[i];
        }
        ok &= accel(plant, ext, qt, qdt, tau, k4v);
        for (int i = 0; i < NJ; i++) {
            k4q[i] = qdt[i];
            q[i] += dt / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
            qd[i] += dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
        }
        if (!ok)
            return *k_out = k, ST_SINGULAR;
    }
    *k_out = n_steps;
    return ST_OK;
}
