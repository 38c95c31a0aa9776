/* _scfparse: the fast reader of .scf text, a stream of decimal numbers.
 *
 * parse(buffer, *, float32=False, threads=0) -> (values, error)
 *
 *   buffer  any contiguous bytes-like object (read through the buffer protocol, not copied)
 *   values  a bytearray of native-endian float64 (float32 when float32 is true): every
 *           number before the first bad token, in file order (Python wraps it with
 *           numpy.frombuffer(values, numpy.float64))
 *   error   None, or (offset, length) of the first bad token in file order
 *   threads how many chunks to parse in parallel: 0 is one per core, at most 8, and none
 *           smaller than 1 MiB
 *
 * Grammar of a number: [+-] digits [. digits] [(e|E) [+-] digits], with at least one digit
 * before the exponent; ".5" and "5." are numbers. Tokens are separated by space, tab, \r,
 * \n, \v and \f; '#' starts a comment that runs to the next '\n', also straight after a
 * number ("0.5#c"). Anything else (nan, inf, 0x1p3, 1_000, 1,5, bytes >= 0x80...) is a bad
 * token, which runs to the next separator or '#'.
 *
 * Conversion, correctly rounded (what Python's float() gives) for every input: up to 19
 * significant digits are gathered into a uint64, later ones only move the decimal exponent.
 * When the digits fit 53 bits and 10^|e| <= 10^22 (both exact doubles), one IEEE
 * multiplication or division is the correctly rounded double (Clinger's fast path): every
 * number that write_scf writes but the tiniest (below 1e-13) goes this way. Otherwise the
 * digits are written out again as "DIGITSeEXP" (no decimal point, so the locale cannot
 * matter) for the C library's strtod, which rounds correctly; past 19 digits, up to 800 of
 * them (see long_convert). float32 values are that double rounded to float32, exactly what
 * numpy.float32(float(token)) is.
 *
 * Speed (a 1M-sphere file, 82 MB, about 62 ms on one core, measured): the text is scanned
 * 64 bytes at a time for separators, digits, dots and '#' (SSE2 compares; plain 64-bit
 * arithmetic where there is no SSE2), so where a number starts never waits for the number
 * before it to be read; a token of the usual shape ([+-] digits [. digits], 15 digits at
 * most) is then read from its 16 bytes with no branch on its digits (mask_token), anything
 * else by the scalar readers. Large buffers are cut into chunks, each starting right after a
 * '\n' so that no chunk starts inside a comment or a token, and parsed in parallel with the
 * GIL released, straight into the result; the first bad token in file order is reported.
 */

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <pthread.h>
#include <stdio.h>
#include <sched.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#define MAX_THREADS 8
#define MIN_CHUNK (1 << 20) /* below this many bytes a chunk is not worth a thread */
#define MAX_DIGITS 19       /* 10^19 - 1 < 2^64 */
#define EXP_LIMIT 100000    /* |exponents| beyond this give inf or 0 anyway */
#define EXP_DIGITS_LIMIT ((int64_t)1 << 60) /* written exponents are gathered up to this */
#define PREFETCH_AHEAD 2048 /* bytes ahead of the parser: the hardware's prefetch is not enough */
#define EXACT_DIGITS 800    /* significant digits that decide the rounding of a long number */

/* byte classes */
enum { C_OTHER = 0, C_SPACE = 1, C_HASH = 2 };
static unsigned char byte_class[256];

static const double pow10_exact[23] = {
    1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
    1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
};

static const uint64_t pow10_u64[17] = {
    1ULL,          10ULL,          100ULL,          1000ULL,          10000ULL,
    100000ULL,     1000000ULL,     10000000ULL,     100000000ULL,     1000000000ULL,
    10000000000ULL, 100000000000ULL, 1000000000000ULL, 10000000000000ULL, 100000000000000ULL,
    1000000000000000ULL, 10000000000000000ULL,
};

static inline int is_digit(unsigned char c) { return (unsigned char)(c - '0') < 10; }

/* ---- 8 digits at a time ------------------------------------------------------------------ */

/* Up to 8 bytes from p, first byte lowest; zero bytes past end (they are not digits). */
static inline uint64_t load8(const unsigned char *p, const unsigned char *end)
{
    uint64_t x = 0;
    if (end - p >= 8)
        memcpy(&x, p, 8);
    else if (p < end)
        memcpy(&x, p, (size_t)(end - p));
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    x = __builtin_bswap64(x);
#endif
    return x;
}

/* How many of the bytes of x, from the first, are ASCII digits (0..8); no carries between
 * bytes, no branches. */
static inline int digit_run(uint64_t x)
{
    const uint64_t high = 0x8080808080808080ULL, low7 = 0x7f7f7f7f7f7f7f7fULL;
    uint64_t low = x & low7;
    uint64_t ge_0 = (low + 0x5050505050505050ULL) & high; /* byte & 0x7f >= '0' */
    uint64_t gt_9 = (low + 0x4646464646464646ULL) & high; /* byte & 0x7f > '9' */
    uint64_t not_digit = ~(ge_0 & ~gt_9 & ~x) & high;     /* ... and byte < 0x80 */
    return not_digit ? __builtin_ctzll(not_digit) >> 3 : 8;
}

/* The value of the first n (0..8) digit bytes of x. */
static inline uint64_t run_value(uint64_t x, int n)
{
    /* the digits to the top, zero (digit) bytes below; two shifts so that n = 0 is defined */
    uint64_t v = (x & 0x0f0f0f0f0f0f0f0fULL) << (4 * (8 - n)) << (4 * (8 - n));
    v = v * 10 + (v >> 8); /* pairs of digits */
    v = (((v & 0x000000FF000000FFULL) * 0x000F424000000064ULL) +
         (((v >> 16) & 0x000000FF000000FFULL) * 0x0000271000000001ULL)) >> 32;
    return v;
}

/* ---- digits to a double ------------------------------------------------------------------ */

/* The correctly rounded double of mant * 10^e (mant > 0), by the C library. */
static double slow_convert(uint64_t mant, long e)
{
    char text[64];
    char digits[24];
    int n = 0, k = 0;
    while (mant) {
        digits[n++] = (char)('0' + mant % 10);
        mant /= 10;
    }
    while (n) text[k++] = digits[--n];
    text[k++] = 'e';
    if (e < 0) {
        text[k++] = '-';
        e = -e;
    }
    n = 0;
    do {
        digits[n++] = (char)('0' + e % 10);
        e /= 10;
    } while (e);
    while (n) text[k++] = digits[--n];
    text[k] = '\0';
    return strtod(text, NULL); /* ERANGE is fine: inf, or a subnormal or zero result */
}

/* The correctly rounded double of the mantissa [p, stop) (digits, maybe a '.') with more than
 * 19 significant digits, times 10^e10, e10 being the exponent of its first 19 digits: up to
 * 800 significant digits go to strtod (a halfway point between two doubles has at most 767),
 * and a final '1' stands for any nonzero digit after them, which keeps the rounding. */
static double long_convert(const unsigned char *p, const unsigned char *stop, int64_t e10)
{
    char text[EXACT_DIGITS + 1 + 32];
    int k = 0;
    for (; p < stop; p++) {
        if (*p == '.' || (k == 0 && *p == '0')) continue;
        if (k < EXACT_DIGITS) {
            text[k++] = (char)*p;
        } else if (*p != '0') {
            text[k++] = '1';
            break;
        }
    }
    e10 -= k - MAX_DIGITS;
    if (e10 > EXP_LIMIT) e10 = EXP_LIMIT;
    if (e10 < -EXP_LIMIT - 2 * EXACT_DIGITS) e10 = -EXP_LIMIT - 2 * EXACT_DIGITS;
    snprintf(text + k, 32, "e%ld", (long)e10);
    return strtod(text, NULL);
}

static inline double to_double(uint64_t mant, long e)
{
    if (mant == 0) return 0.0;
    if (mant <= ((uint64_t)1 << 53)) {
        if (e < 0 && e >= -22) return (double)mant / pow10_exact[-e];
        if (e >= 0 && e <= 22) return (double)mant * pow10_exact[e];
        if (e > 22 && e <= 22 + 15) {
            /* mant * 10^(e-22) may still be an exact integer below 2^53 */
            uint64_t m = mant;
            long k = e - 22;
            while (k-- && m <= ((uint64_t)1 << 53) / 10) m *= 10;
            if (k < 0) return (double)m * 1e22;
        }
    }
    return slow_convert(mant, e);
}

/* v, negated when negative is 1, without a branch (the sign of a center is a coin toss) */
static inline double with_sign(double v, int negative)
{
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    bits ^= (uint64_t)negative << 63;
    memcpy(&v, &bits, sizeof v);
    return v;
}

/* ---- one number ---------------------------------------------------------------------------- */

/* Digits of one part of a number (integer or fraction) into *mant from p; returns where they
 * end. *nd counts the significant digits gathered, *kept those gathered by this call; a
 * digit past 19 is not gathered but counted in *dropped. */
static const unsigned char *gather(const unsigned char *p, const unsigned char *end,
                                   uint64_t *mant, int *nd, int *kept, int64_t *dropped)
{
    while (p < end && is_digit(*p)) {
        if (*nd < MAX_DIGITS) {
            *mant = *mant * 10 + (uint64_t)(*p - '0');
            (*nd)++;
            (*kept)++;
        } else {
            (*dropped)++;
        }
        p++;
    }
    return p;
}

/* The general reader: the number that starts at p, into *value; returns where it ends, or
 * NULL when the token at p is not a number. */
static const unsigned char *scan_number(const unsigned char *p, const unsigned char *end,
                                        double *value)
{
    const unsigned char *digits, *fraction, *mantissa_end;
    int negative = 0, nd = 0, kept = 0;
    uint64_t mant = 0;
    int64_t e10 = 0, dropped = 0; /* bounded by the buffer length and EXP_DIGITS_LIMIT */

    if (*p == '+' || *p == '-') negative = *p++ == '-';
    digits = p;
    while (p < end && *p == '0') p++; /* leading zeros are not significant */
    p = gather(p, end, &mant, &nd, &kept, &dropped);
    e10 += dropped; /* integer digits not gathered: a factor 10 each */
    if (p < end && *p == '.') {
        fraction = ++p;
        if (nd == 0)
            while (p < end && *p == '0') p++;
        e10 -= p - fraction; /* the fraction's leading zeros */
        kept = 0;
        p = gather(p, end, &mant, &nd, &kept, &dropped);
        e10 -= kept; /* fraction digits not gathered do not count */
        if (p == digits + 1) return NULL; /* "." alone, or with a sign */
    } else if (p == digits) {
        return NULL; /* no digit */
    }
    mantissa_end = p;
    if (p < end && (*p == 'e' || *p == 'E')) {
        int eneg = 0;
        int64_t ev = 0;
        p++;
        if (p < end && (*p == '+' || *p == '-')) eneg = *p++ == '-';
        if (p >= end || !is_digit(*p)) return NULL;
        while (p < end && is_digit(*p)) {
            if (ev < EXP_DIGITS_LIMIT / 10) ev = ev * 10 + (*p - '0');
            p++;
        }
        e10 += eneg ? -ev : ev;
    }
    if (p < end && byte_class[*p] == C_OTHER) return NULL;
    if (dropped) {
        *value = long_convert(digits, mantissa_end, e10);
    } else {
        if (e10 > EXP_LIMIT) e10 = EXP_LIMIT;
        if (e10 < -EXP_LIMIT) e10 = -EXP_LIMIT;
        *value = to_double(mant, (long)e10);
    }
    *value = with_sign(*value, negative);
    return p;
}

/* The usual number, [+-] up to 7 digits [. up to 15 digits] and no exponent, that is the
 * whole token [p, stop), into *value with no branch on the digits; 0 for anything else
 * (which may still be a number: scan_number decides). Bytes up to end may be read. */
static inline int quick_token(const unsigned char *p, const unsigned char *stop,
                              const unsigned char *end, double *value)
{
    const unsigned char *q;
    int negative = *p == '-';
    uint64_t x, mant;
    int n0, n1 = 0, n2 = 0;

    p += (*p == '-') | (*p == '+');
    x = load8(p, end);
    n0 = digit_run(x);
    mant = run_value(x, n0);
    q = p + n0;
    if (q < stop && *q == '.') {
        uint64_t x1 = load8(q + 1, end), x2 = load8(end - q > 9 ? q + 9 : end, end);
        n1 = digit_run(x1);
        n2 = digit_run(x2);
        if (n1 < 8) n2 = 0;
        mant = mant * pow10_u64[n1 + n2] + run_value(x1, n1) * pow10_u64[n2] + run_value(x2, n2);
        q += 1 + n1 + n2;
    }
    /* not all of the token, or 8+ integer digits, 16+ fraction digits, no digit at all, more
     * than 19 digits (mant may have wrapped around then) or more than 53 bits */
    if (q != stop || n0 == 8 || n2 == 8 || n0 + n1 + n2 == 0 || n0 + n1 + n2 > MAX_DIGITS ||
        mant > ((uint64_t)1 << 53))
        return 0;
    *value = with_sign((double)mant / pow10_exact[n1 + n2], negative);
    return 1;
}

/* What the 64 bytes of a block are: bit i of each mask tells about byte i. */
typedef struct {
    uint64_t space, hash; /* separators, '#' */
#if defined(__SSE2__)
    uint64_t digit, dot; /* '0'..'9', '.' */
#endif
} masks_t;

static inline masks_t block_masks(const unsigned char *p)
{
    masks_t m = {0};
    int i;
#if defined(__SSE2__)
    const __m128i blank = _mm_set1_epi8(' '), tab = _mm_set1_epi8('\t'), four = _mm_set1_epi8(4),
                  sharp = _mm_set1_epi8('#'), zero = _mm_set1_epi8('0'), nine = _mm_set1_epi8(9),
                  point = _mm_set1_epi8('.');
    for (i = 0; i < 4; i++) {
        __m128i x = _mm_loadu_si128((const __m128i *)(p + 16 * i));
        __m128i control = _mm_sub_epi8(x, tab); /* \t \n \v \f \r: 0..4 */
        __m128i value = _mm_sub_epi8(x, zero);  /* '0'..'9': 0..9 */
        __m128i ws = _mm_or_si128(_mm_cmpeq_epi8(x, blank),
                                  _mm_cmpeq_epi8(_mm_min_epu8(control, four), control));
        m.space |= (uint64_t)(uint16_t)_mm_movemask_epi8(ws) << (16 * i);
        m.hash |= (uint64_t)(uint16_t)_mm_movemask_epi8(_mm_cmpeq_epi8(x, sharp)) << (16 * i);
        m.digit |= (uint64_t)(uint16_t)_mm_movemask_epi8(
                       _mm_cmpeq_epi8(_mm_min_epu8(value, nine), value)) << (16 * i);
        m.dot |= (uint64_t)(uint16_t)_mm_movemask_epi8(_mm_cmpeq_epi8(x, point)) << (16 * i);
    }
#else
    const uint64_t high = 0x8080808080808080ULL, low7 = 0x7f7f7f7f7f7f7f7fULL;
    for (i = 0; i < 8; i++) {
        uint64_t x, low, v, eq_blank, eq_sharp, control;
        memcpy(&x, p + 8 * i, 8);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
        x = __builtin_bswap64(x);
#endif
        low = x & low7;
        v = x ^ 0x2020202020202020ULL;
        eq_blank = ~(((v & low7) + low7) | v) & high;
        v = x ^ 0x2323232323232323ULL;
        eq_sharp = ~(((v & low7) + low7) | v) & high;
        /* 0x09..0x0d: (low + 0x77) reaches 0x80, (low + 0x72) does not */
        control = (low + 0x7777777777777777ULL) & ~(low + 0x7272727272727272ULL) & ~x & high;
        m.space |= ((((eq_blank | control) >> 7) * 0x0102040810204080ULL) >> 56) << (8 * i);
        m.hash |= (((eq_sharp >> 7) * 0x0102040810204080ULL) >> 56) << (8 * i);
    }
#endif
    return m;
}

#if defined(__SSE2__)
/* 16 bytes 0x00, then 16 bytes 0xff: 16 bytes from ramp + 16 - a have lanes a..15 set */
static const unsigned char ramp[32] = {
    0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
    255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255,
};

static inline __m128i lanes_from(int a) /* lanes a..15 (0 <= a <= 16) */
{
    return _mm_loadu_si128((const __m128i *)(ramp + 16 - a));
}

/* The token [s, e) of the block at p, found by its masks, if it is [+-] digits [. digits]
 * with at most 16 bytes after the sign, into *value with SSE2 and no branch on the digits;
 * 0 for anything else. The 16 bytes that end at the token's end are read, so at least 16
 * bytes must be readable before p + e. */
static inline int mask_token(const unsigned char *p, int s, int e, const masks_t *m,
                             double *value)
{
    int negative = p[s] == '-';
    int d0 = s + (negative | (p[s] == '+')); /* first digit (or dot) */
    int length = e - d0, dot, fraction;
    uint64_t token = ((1ULL << e) - 1) & ~((1ULL << d0) - 1); /* e < 64: a separator's index */
    uint64_t odd = token & ~m->digit; /* no digit: at most one, the dot */
    __m128i x, y, pairs, quads, octets;
    uint64_t mant;

    /* 1 to 15 digits, and nothing else but one dot */
    if ((odd & ~m->dot) | (odd & (odd - 1)) || (unsigned)(length - (odd != 0) - 1) > 14)
        return 0;
    x = _mm_sub_epi8(_mm_loadu_si128((const __m128i *)(p + e - 16)), _mm_set1_epi8('0'));
    if (odd) { /* the integer digits one lane up, over the dot */
        dot = __builtin_ctzll(odd);
        fraction = e - dot - 1;
        __m128i after = lanes_from(16 - fraction);
        __m128i before = _mm_andnot_si128(after, lanes_from(16 - length + 1));
        y = _mm_or_si128(_mm_and_si128(x, after), _mm_and_si128(_mm_slli_si128(x, 1), before));
    } else {
        fraction = 0;
        y = _mm_and_si128(x, lanes_from(16 - length));
    }
    /* 16 digits, the first most significant, to two 8-digit numbers */
    pairs = _mm_packs_epi32(
        _mm_madd_epi16(_mm_unpacklo_epi8(y, _mm_setzero_si128()), _mm_set1_epi32(0x0001000A)),
        _mm_madd_epi16(_mm_unpackhi_epi8(y, _mm_setzero_si128()), _mm_set1_epi32(0x0001000A)));
    quads = _mm_madd_epi16(pairs, _mm_set1_epi32(0x00010064));
    octets = _mm_madd_epi16(_mm_packs_epi32(quads, quads), _mm_set1_epi32(0x00012710));
    mant = (uint64_t)(uint32_t)_mm_cvtsi128_si32(octets) * 100000000ULL +
           (uint32_t)_mm_cvtsi128_si32(_mm_srli_si128(octets, 4));
    /* at most 15 digits: below 2^53, and 10^fraction is exact */
    *value = with_sign((double)mant / pow10_exact[fraction], negative);
    return 1;
}
#endif

/* ---- one chunk ----------------------------------------------------------------------------- */

typedef struct {
    const unsigned char *start, *end; /* the chunk of text: [start, end) */
    int single;                       /* store float32 (else float64) */
    size_t size;                      /* bytes per value */
    char *region;                     /* its place in the result, room for `room` values */
    Py_ssize_t room;
    char *extra;                      /* malloc'ed: the values past `room` */
    Py_ssize_t extra_capacity;
    Py_ssize_t count;                 /* values parsed, region first, then extra */
    const unsigned char *bad;         /* first bad token, or NULL */
    Py_ssize_t bad_length;
    int nomem;
} chunk_t;

/* On to a (larger) extra buffer; 0 when out of memory. */
static int grow(chunk_t *c)
{
    Py_ssize_t capacity = c->extra_capacity < 4096 ? 4096 : c->extra_capacity * 2;
    char *extra;
    if ((size_t)capacity > (size_t)PY_SSIZE_T_MAX / c->size) return 0;
    extra = realloc(c->extra, (size_t)capacity * c->size);
    if (extra == NULL) return 0;
    c->extra = extra;
    c->extra_capacity = capacity;
    return 1;
}

/* On to (more) room in the extra buffer, when *at has reached *stop; 0 when out of memory. */
static int more_room(chunk_t *c, char **at, char **stop)
{
    Py_ssize_t used = c->extra ? (Py_ssize_t)((*at - c->extra) / (Py_ssize_t)c->size) : 0;
    if (!grow(c)) return 0;
    *at = c->extra + used * (Py_ssize_t)c->size;
    *stop = c->extra + c->extra_capacity * (Py_ssize_t)c->size;
    return 1;
}

/* Store v as the next value. */
#define STORE(v)                                                                            \
    do {                                                                                    \
        if (at == stop && !more_room(c, &at, &stop)) {                                      \
            c->nomem = 1;                                                                   \
            goto finish;                                                                    \
        }                                                                                   \
        if (single) {                                                                       \
            float f = (float)(v);                                                           \
            memcpy(at, &f, sizeof f);                                                       \
            at += sizeof f;                                                                 \
        } else {                                                                            \
            double d = (v);                                                                 \
            memcpy(at, &d, sizeof d);                                                       \
            at += sizeof d;                                                                 \
        }                                                                                   \
    } while (0)

static inline __attribute__((always_inline)) void parse_chunk_as(chunk_t *c, const int single)
{
    const unsigned char *p = c->start, *end = c->end;
    char *at = c->region, *stop = c->region + c->room * (Py_ssize_t)c->size; /* the room */

    while (p < end) {
        unsigned char cls;
        const unsigned char *next;
        double v;

        /* 64 bytes at a time: separators found by mask first, so that where a number starts
         * does not wait for the number before it to be read. p is at a separator or at the
         * start of a token. */
        if (end - p >= 64) {
            masks_t m;
            /* measured: without it the loop waits for memory, 5x slower on a large buffer */
            __builtin_prefetch(p + PREFETCH_AHEAD);
            m = block_masks(p);
            uint64_t space = m.space;
            int limit = m.hash ? __builtin_ctzll(m.hash) : 64; /* up to the first '#' */
#if defined(__SSE2__)
            const int wide = p - c->start >= 16; /* 16 bytes before each token's end */
#endif
            uint64_t valid = limit == 64 ? ~0ULL : ((1ULL << limit) - 1);
            uint64_t starts = ~space & ((space << 1) | 1) & valid;
            uint64_t ends = space & ~(space << 1) & ~1ULL & valid;
            const unsigned char *resume;
            while (ends) { /* each end closes the first start left */
                int s = __builtin_ctzll(starts), e = __builtin_ctzll(ends);
                starts &= starts - 1;
                ends &= ends - 1;
                if (
#if defined(__SSE2__)
                    !(wide && mask_token(p, s, e, &m, &v)) &&
#endif
                    !quick_token(p + s, p + e, end, &v) && scan_number(p + s, end, &v) == NULL) {
                    p += s; /* a bad token */
                    goto bad;
                }
                STORE(v);
            }
            /* a token left goes on past the block or to a '#': it starts the next round */
            resume = starts ? p + __builtin_ctzll(starts) : p + limit;
            if (resume != p) {
                p = resume;
                continue;
            }
        }

        /* one separator, comment or token at a time */
        cls = byte_class[*p];
        if (cls == C_SPACE) {
            p++;
            continue;
        }
        if (cls == C_HASH) {
            const unsigned char *nl = memchr(p, '\n', (size_t)(end - p));
            p = nl ? nl + 1 : end;
            continue;
        }
        next = scan_number(p, end, &v);
        if (next == NULL) goto bad;
        p = next;
        STORE(v);
    }
    goto finish;

bad: /* p is at a bad token: it runs to a separator or '#' */
    c->bad = p;
    while (p < end && byte_class[*p] == C_OTHER) p++;
    c->bad_length = p - c->bad;

finish:
    if (c->extra)
        c->count = c->room + (at - c->extra) / (Py_ssize_t)c->size;
    else
        c->count = (at - c->region) / (Py_ssize_t)c->size;
}
#undef STORE

static void parse_chunk(chunk_t *c)
{
    if (c->single)
        parse_chunk_as(c, 1); /* one copy of the loop for each type */
    else
        parse_chunk_as(c, 0);
}

static void *run_chunk(void *arg)
{
    parse_chunk((chunk_t *)arg);
    return NULL;
}

static int cpu_count(void)
{
#ifdef CPU_COUNT
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof set, &set) == 0) {
        int n = CPU_COUNT(&set);
        if (n > 0) return n;
    }
#endif
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}

/* ---- parse() ------------------------------------------------------------------------------- */

static PyObject *parse(PyObject *self, PyObject *args, PyObject *kwargs)
{
    static char *keywords[] = {"buffer", "float32", "threads", NULL};
    Py_buffer view;
    int single = 0, threads = 0;
    chunk_t chunks[MAX_THREADS];
    pthread_t handles[MAX_THREADS];
    int started[MAX_THREADS];
    int n = 1, i, last, nomem = 0, first_bad = -1, overflow = 0;
    Py_ssize_t total = 0, length, room = 0;
    size_t size;
    const unsigned char *data;
    PyObject *values = NULL, *error = NULL, *result = NULL;
    (void)self;

    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "y*|$pi:parse", keywords, &view, &single,
                                     &threads))
        return NULL;
    data = (const unsigned char *)view.buf;
    length = view.len;
    size = single ? sizeof(float) : sizeof(double);

    if (threads > 0) {
        n = threads < MAX_THREADS ? threads : MAX_THREADS;
    } else if (length >= 2 * MIN_CHUNK) {
        n = cpu_count();
        if (n > MAX_THREADS) n = MAX_THREADS;
        if (n > length / MIN_CHUNK) n = (int)(length / MIN_CHUNK);
        if (n < 1) n = 1;
    }
    memset(chunks, 0, sizeof chunks);
    memset(started, 0, sizeof started);

    /* Cut at line starts: chunk i + 1 begins right after the first '\n' at or after
     * (i + 1) * length / n, so no chunk starts inside a comment or a token. Each chunk gets
     * room in the result for one value per 8 bytes of its text (write_scf's numbers take
     * about 12); a chunk with more values goes on in a buffer of its own. */
    {
        const unsigned char *at = data, *end = data + length;
        for (i = 0; i < n; i++) {
            const unsigned char *stop = end;
            if (i + 1 < n) {
                const unsigned char *target = data + (Py_ssize_t)((double)length * (i + 1) / n);
                const unsigned char *nl;
                if (target < at) target = at;
                nl = target < end ? memchr(target, '\n', (size_t)(end - target)) : NULL;
                stop = nl ? nl + 1 : end;
            }
            chunks[i].start = at;
            chunks[i].end = stop;
            chunks[i].single = single;
            chunks[i].size = size;
            chunks[i].room = (stop - at) / 8 + 16;
            room += chunks[i].room;
            at = stop;
        }
    }
    /* The pages of the room that no value is written to are never touched, so cost nothing. */
    if ((size_t)room > (size_t)PY_SSIZE_T_MAX / size) {
        PyBuffer_Release(&view);
        return PyErr_NoMemory();
    }
    values = PyByteArray_FromStringAndSize(NULL, room * (Py_ssize_t)size);
    if (values == NULL) {
        PyBuffer_Release(&view);
        return NULL;
    }
    {
        char *at = PyByteArray_AS_STRING(values);
        for (i = 0; i < n; i++) {
            chunks[i].region = at;
            at += chunks[i].room * (Py_ssize_t)size;
        }
    }

    /* values is ours alone until it is returned: writing to it without the GIL is safe */
    Py_BEGIN_ALLOW_THREADS
    for (i = 1; i < n; i++)
        started[i] = pthread_create(&handles[i], NULL, run_chunk, &chunks[i]) == 0;
    parse_chunk(&chunks[0]);
    for (i = 1; i < n; i++) {
        if (started[i])
            pthread_join(handles[i], NULL);
        else
            parse_chunk(&chunks[i]); /* no thread to be had: parse it here */
    }
    Py_END_ALLOW_THREADS

    for (i = 0; i < n && first_bad < 0; i++)
        if (chunks[i].bad) first_bad = i;
    last = first_bad >= 0 ? first_bad : n - 1;
    for (i = 0; i <= last; i++) {
        if (chunks[i].nomem) nomem = 1;
        if (chunks[i].count > chunks[i].room) overflow = 1;
        total += chunks[i].count;
    }
    if (nomem) {
        PyErr_NoMemory();
        goto done;
    }

    /* The values of chunks 0..last, one after the other. */
    if (overflow) { /* into a new bytearray of the right size */
        PyObject *all = PyByteArray_FromStringAndSize(NULL, total * (Py_ssize_t)size);
        char *to;
        if (all == NULL) goto done;
        to = PyByteArray_AS_STRING(all);
        for (i = 0; i <= last; i++) {
            Py_ssize_t in_room = chunks[i].count < chunks[i].room ? chunks[i].count
                                                                  : chunks[i].room;
            if (in_room) memcpy(to, chunks[i].region, (size_t)in_room * size);
            to += in_room * (Py_ssize_t)size;
            if (chunks[i].count > in_room) {
                memcpy(to, chunks[i].extra, (size_t)(chunks[i].count - in_room) * size);
                to += (chunks[i].count - in_room) * (Py_ssize_t)size;
            }
        }
        Py_SETREF(values, all);
    } else { /* in place: close the gaps */
        char *to = PyByteArray_AS_STRING(values) + chunks[0].count * (Py_ssize_t)size;
        for (i = 1; i <= last; i++) {
            if (chunks[i].count && to != chunks[i].region)
                memmove(to, chunks[i].region, (size_t)chunks[i].count * size);
            to += chunks[i].count * (Py_ssize_t)size;
        }
        if (PyByteArray_Resize(values, total * (Py_ssize_t)size) < 0) goto done;
    }

    if (first_bad >= 0)
        error = Py_BuildValue("(nn)", (Py_ssize_t)(chunks[first_bad].bad - data),
                              chunks[first_bad].bad_length);
    else
        error = Py_NewRef(Py_None);
    if (error != NULL) result = PyTuple_Pack(2, values, error);

done:
    for (i = 0; i < n; i++) free(chunks[i].extra);
    PyBuffer_Release(&view);
    Py_XDECREF(values);
    Py_XDECREF(error);
    return result;
}

static PyMethodDef methods[] = {
    {"parse", (PyCFunction)(void (*)(void))parse, METH_VARARGS | METH_KEYWORDS,
     "parse(buffer, *, float32=False, threads=0) -> (values, error)\n\n"
     "Read the decimal numbers of .scf text (whitespace-separated, '#' comments to the end\n"
     "of the line). values: a bytearray of native float64 (float32 if float32 is true), all\n"
     "numbers before the first bad token, in order; error: None, or (offset, length) of\n"
     "that token. threads: how many chunks to parse in parallel (0: one per core, at most\n"
     "8, none under 1 MiB)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "holorender.formats._scfparse",
    "Multi-threaded parser of .scf number streams (see parse).", -1, methods,
    NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__scfparse(void)
{
    int i;
    for (i = 0; i < 256; i++) byte_class[i] = C_OTHER;
    byte_class[' '] = byte_class['\t'] = byte_class['\n'] = C_SPACE;
    byte_class['\r'] = byte_class['\v'] = byte_class['\f'] = C_SPACE;
    byte_class['#'] = C_HASH;
    return PyModule_Create(&module);
}
