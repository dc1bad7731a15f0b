/* The decoder's hot loop in C: the common board lines to the very objects the Python fast
 * paths build, every other line to the Python path.
 *
 * The contract is fast_parsers.py's: a line this code is not sure of is handed, whole, to
 * the Python callable `slow`, which has the last word. So this file may refuse too much,
 * never accept differently; tests compare it with the reference parser on every vector and
 * on fuzzed lines and blocks. It accepts only the strict shapes the firmware prints:
 * numbers as -?digits(.digits)?, single spaces and tabs, known type names. Building the
 * frozen slotted dataclasses goes through their slot descriptors, as fast_parsers does, so
 * the objects are the same: same class, same fields, no __init__ run.
 *
 * The input is one ASCII str of whole lines joined by '\n'. A line with a '\r' in it, a
 * "\tCS " field or more than `limit` characters goes to `slow` untouched: the Python
 * path strips the line end's '\r', checks the checksum and reports the over-long line.
 */
#define _GNU_SOURCE /* memmem */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <structmember.h>
#include <string.h>

typedef struct {
    PyTypeObject *cls;
    Py_ssize_t offsets[5]; /* of each slot in the object: set once, on a new object */
} Kind;

enum { K_LOG, K_PONG, K_BSENSE, K_MSENSE, K_DSENSE, K_DREADING, K_STATS, K_COUNT };

static Kind kinds[K_COUNT];
static PyObject *levels[256]; /* LogLevel member by its letter */
static int configured = 0;

static const double POW10[] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7,
                               1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};

/* ------------------------------------------------------------------ numbers, strictly
 * Each scan starts at a token (p may be NULL: an earlier step failed) and returns the
 * pointer just past it, which must be a separator (space, tab) or the end; NULL when the
 * token is not in the strict shape, and the Python path decides the line. */

#define ENDS(q, end) ((q) == (end) || *(q) == ' ' || *(q) == '\t')

/* -?[0-9]{1,18}: a longer or odder integer is the Python path's. */
static const char *
scan_int(const char *p, const char *end, long long *out)
{
    if (p == NULL) return NULL;
    int neg = p < end && *p == '-';
    const char *q = p + neg, *start = q;
    long long v = 0;
    while (q < end && (unsigned)(*q - '0') <= 9) {
        if (q - start == 18) return NULL;
        v = v * 10 + (*q - '0');
        q++;
    }
    if (q == start || !ENDS(q, end)) return NULL;
    *out = neg ? -v : v;
    return q;
}

/* -?[0-9]+(\.[0-9]+)? to the correctly rounded double, as float() gives. Up to 15 digits
 * the value is m / 10^k with both exact, and one IEEE division rounds correctly; longer
 * numbers go through CPython's own correctly rounded strtod. `dot` says if it had one. */
static const char *
scan_float(const char *p, const char *end, double *out, int *dot)
{
    if (p == NULL) return NULL;
    int neg = p < end && *p == '-';
    const char *q = p + neg;
    unsigned long long m = 0;
    int digits = 0, frac = -1;
    for (; q < end; q++) {
        unsigned d = (unsigned)(*q - '0');
        if (d <= 9) {
            if (digits < 19) m = m * 10 + d;
            digits++;
            frac += frac >= 0;
        }
        else if (*q == '.' && frac < 0 && digits > 0)
            frac = 0;
        else
            break;
    }
    if (digits == 0 || frac == 0 || !ENDS(q, end)) return NULL;
    if (dot != NULL) *dot = frac > 0;
    if (frac < 0) frac = 0;
    if (digits <= 15) {
        double v = (double)m / POW10[frac];
        *out = neg ? -v : v;
        return q;
    }
    char buf[64];
    Py_ssize_t len = q - p;
    if (len >= (Py_ssize_t)sizeof(buf)) return NULL;
    memcpy(buf, p, (size_t)len);
    buf[len] = '\0';
    char *stop = NULL;
    double v = PyOS_string_to_double(buf, &stop, NULL);
    if (v == -1.0 && PyErr_Occurred()) {
        PyErr_Clear();
        return NULL;
    }
    if (stop != buf + len) return NULL;
    *out = v;
    return q;
}

/* A name: one or more characters up to a separator. */
static const char *
scan_name(const char *p, const char *end)
{
    const char *q = p;
    while (q < end && *q != ' ' && *q != '\t') q++;
    return q == p ? NULL : q;
}

/* The start of the next token of this field, if a single space follows `q`. */
static const char *
after_space(const char *q, const char *end)
{
    return q != NULL && q < end && *q == ' ' ? q + 1 : NULL;
}

/* True if `q` ends the field: a tab or the end of the line. */
static int
field_end(const char *q, const char *end)
{
    return q != NULL && (q == end || *q == '\t');
}

static PyObject *
new_of(int kind)
{
    PyTypeObject *cls = kinds[kind].cls;
    return cls->tp_alloc(cls, 0);
}

/* Set slot `i` of an object new_of() just made (its slots are all NULL, nobody else has
 * it): what the slot's member descriptor would do, without the lookups. Steals `value`;
 * 0 on success, -1 if `value` is NULL. */
static int
put(PyObject *obj, int kind, int i, PyObject *value)
{
    if (value == NULL) return -1;
    *(PyObject **)((char *)obj + kinds[kind].offsets[i]) = value;
    return 0;
}

/* A one-slot message around `value` (stolen); NULL if value is NULL. */
static PyObject *
wrap(int kind, PyObject *value)
{
    if (value == NULL) return NULL;
    PyObject *obj = new_of(kind);
    if (obj == NULL || put(obj, kind, 0, value) < 0) {
        if (obj == NULL) Py_DECREF(value);
        Py_XDECREF(obj);
        return NULL;
    }
    return obj;
}

/* The names the board repeats (D1, M0, VBUS, HEAP_FREE, ...) as str objects made and
 * hashed once: a dict insert then neither allocates nor hashes. A slot holds the last
 * name that hashed to it, so the table stays small whatever the board sends. */
#define NAME_SLOTS 256
#define NAME_LEN_MAX 16
static struct {
    PyObject *str;
    Py_ssize_t len;
    char text[NAME_LEN_MAX];
} names[NAME_SLOTS];

static PyObject *
name_of(const char *p, Py_ssize_t n)
{
    if (n > NAME_LEN_MAX) return PyUnicode_FromStringAndSize(p, n);
    unsigned h = 2166136261u;
    for (Py_ssize_t i = 0; i < n; i++) h = (h ^ (unsigned char)p[i]) * 16777619u;
    h = (h ^ (h >> 16)) % NAME_SLOTS;
    if (names[h].str != NULL && names[h].len == n && memcmp(names[h].text, p, (size_t)n) == 0)
        return Py_NewRef(names[h].str);
    PyObject *str = PyUnicode_FromStringAndSize(p, n);
    if (str == NULL || PyObject_Hash(str) == -1) {
        Py_XDECREF(str);
        return NULL;
    }
    Py_XSETREF(names[h].str, Py_NewRef(str));
    names[h].len = n;
    memcpy(names[h].text, p, (size_t)n);
    return str;
}

/* Store `value` (stolen) under the name [p, p+n) in `dict`; 0 on success. */
static int
store(PyObject *dict, const char *p, Py_ssize_t n, PyObject *value)
{
    if (value == NULL) return -1;
    PyObject *key = name_of(p, n);
    if (key == NULL) {
        Py_DECREF(value);
        return -1;
    }
    int rc = PyDict_SetItem(dict, key, value);
    Py_DECREF(key);
    Py_DECREF(value);
    return rc;
}

/* ------------------------------------------------------------------ one parser per type
 * Each gets the line after its "TYPE\t" and returns a new message, or NULL: refused when
 * no exception is set (the Python path then decides), a real error when one is. A field
 * parser stores its field in the dict and returns the pointer to the field's end. */

typedef const char *(*FieldFn)(PyObject *dict, const char *p, const char *end);

/* A dict sized for `n` names: growing one from empty costs a resize or two per line. */
static PyObject *
dict_for(Py_ssize_t n)
{
#if PY_VERSION_HEX < 0x030D0000
    return _PyDict_NewPresized(n);
#else
    (void)n; /* no longer in the headers */
    return PyDict_New();
#endif
}

/* The walk of the tab-separated fields of MSENSE, DSENSE and STATS into one dict. */
static PyObject *
parse_dict_kind(int kind, const char *p, const char *end, Py_ssize_t size, FieldFn each)
{
    PyObject *dict = dict_for(size);
    if (dict == NULL) return NULL;
    for (;;) {
        const char *q = each(dict, p, end);
        if (q == NULL) {
            Py_DECREF(dict);
            return NULL;
        }
        if (q == end) return wrap(kind, dict);
        p = q + 1;
    }
}

/* A new tuple of `n` items; steals them all, NULL if any is NULL. */
static PyObject *
tuple_of(int n, PyObject **items)
{
    PyObject *t = NULL;
    int ok = 1;
    for (int i = 0; i < n; i++) ok = ok && items[i] != NULL;
    if (ok) t = PyTuple_New(n);
    if (t == NULL) {
        for (int i = 0; i < n; i++) Py_XDECREF(items[i]);
        return NULL;
    }
    for (int i = 0; i < n; i++) PyTuple_SET_ITEM(t, i, items[i]);
    return t;
}

/* `M<n> <position> <volts> <amps> <watts>`: the position an int, the rest floats. */
static const char *
motor_field(PyObject *motors, const char *p, const char *end)
{
    long long pos;
    double v, a, w;
    const char *q = scan_name(p, end);
    if (q == NULL || *p != 'M') return NULL;
    const char *r = scan_int(after_space(q, end), end, &pos);
    r = scan_float(after_space(r, end), end, &v, NULL);
    r = scan_float(after_space(r, end), end, &a, NULL);
    r = scan_float(after_space(r, end), end, &w, NULL);
    if (!field_end(r, end)) return NULL;
    PyObject *items[4] = {PyLong_FromLongLong(pos), PyFloat_FromDouble(v), PyFloat_FromDouble(a),
                          PyFloat_FromDouble(w)};
    return store(motors, p, q - p, tuple_of(4, items)) < 0 ? NULL : r;
}

/* `D<id> <temp> <load> <mV>` with, on newer firmware, ` <position>` and ` <0|1>`. */
static const char *
servo_field(PyObject *servos, const char *p, const char *end)
{
    double temp;
    long long load, mv, pos = 0;
    int have_pos = 0, online = -1;
    const char *q = scan_name(p, end);
    if (q == NULL || *p != 'D') return NULL;
    const char *r = scan_float(after_space(q, end), end, &temp, NULL);
    r = scan_int(after_space(r, end), end, &load);
    r = scan_int(after_space(r, end), end, &mv);
    if (r != NULL && r < end && *r == ' ') {
        r = scan_int(r + 1, end, &pos);
        have_pos = 1;
        if (r != NULL && r < end && *r == ' ') {
            const char *f = r + 1;
            if (f == end || (*f != '0' && *f != '1')) return NULL;
            online = *f == '1';
            r = f + 1;
        }
    }
    if (!field_end(r, end)) return NULL;
    PyObject *vals[5] = {
        PyFloat_FromDouble(temp),
        PyLong_FromLongLong(load),
        PyLong_FromLongLong(mv),
        have_pos ? PyLong_FromLongLong(pos) : Py_NewRef(Py_None),
        online < 0 ? Py_NewRef(Py_None) : Py_NewRef(online ? Py_True : Py_False),
    };
    PyObject *reading = NULL;
    for (int i = 0; i < 5; i++)
        if (vals[i] == NULL) goto fail;
    reading = new_of(K_DREADING);
    if (reading == NULL) goto fail;
    for (int i = 0; i < 5; i++) put(reading, K_DREADING, i, vals[i]);
    return store(servos, p, q - p, reading) < 0 ? NULL : r;
fail:
    for (int i = 0; i < 5; i++) Py_XDECREF(vals[i]);
    return NULL;
}

/* `<name> <value>`: an int, or a float where the value has a dot (TEMP). */
static const char *
stat_field(PyObject *values, const char *p, const char *end)
{
    long long i;
    double d;
    int dot = 0;
    const char *q = scan_name(p, end);
    const char *v = after_space(q, end);
    const char *r = scan_int(v, end, &i);
    PyObject *value;
    if (field_end(r, end))
        value = PyLong_FromLongLong(i);
    else if (r = scan_float(v, end, &d, &dot), field_end(r, end) && dot)
        value = PyFloat_FromDouble(d);
    else
        return NULL;
    return store(values, p, q - p, value) < 0 ? NULL : r;
}

/* `TEMP <f>` and `<rail> <volts> <amps> <watts>` fields, in any order; TEMP needed. */
static PyObject *
parse_bsense(const char *p, const char *end)
{
    double temp = 0.0, v, a, w;
    int have_temp = 0;
    PyObject *rails = dict_for(4);
    if (rails == NULL) return NULL;
    for (;;) {
        const char *r;
        if (end - p > 5 && memcmp(p, "TEMP ", 5) == 0) { /* the last TEMP wins, as in Python */
            r = scan_float(p + 5, end, &temp, NULL);
            have_temp = 1;
            if (!field_end(r, end)) goto refuse;
        }
        else {
            const char *q = scan_name(p, end);
            r = scan_float(after_space(q, end), end, &v, NULL);
            r = scan_float(after_space(r, end), end, &a, NULL);
            r = scan_float(after_space(r, end), end, &w, NULL);
            if (!field_end(r, end)) goto refuse;
            PyObject *items[3] = {PyFloat_FromDouble(v), PyFloat_FromDouble(a),
                                  PyFloat_FromDouble(w)};
            if (store(rails, p, q - p, tuple_of(3, items)) < 0) goto refuse;
        }
        if (r == end) break;
        p = r + 1;
    }
    if (!have_temp) goto refuse;
    PyObject *t = PyFloat_FromDouble(temp);
    PyObject *msg = t == NULL ? NULL : new_of(K_BSENSE);
    if (msg == NULL) {
        Py_XDECREF(t);
        goto refuse;
    }
    put(msg, K_BSENSE, 0, t);
    put(msg, K_BSENSE, 1, rails);
    return msg;
refuse:
    Py_DECREF(rails);
    return NULL;
}

static PyObject *
parse_log(PyObject *text, const char *base, const char *p, const char *end)
{
    const char *tab1 = memchr(p, '\t', (size_t)(end - p));
    if (tab1 == NULL) return NULL;
    const char *lv = tab1 + 1;
    const char *tab2 = memchr(lv, '\t', (size_t)(end - lv));
    if (tab2 == NULL) return NULL;
    long long ms;
    if (scan_int(p, end, &ms) != tab1) return NULL;
    Py_ssize_t ln = tab2 - lv;
    unsigned char letter;
    if (ln == 1)
        letter = (unsigned char)lv[0];
    else if (ln == 3 && lv[0] == '[' && lv[2] == ']')
        letter = (unsigned char)lv[1];
    else
        return NULL;
    PyObject *level = levels[letter];
    if (level == NULL) return NULL;
    PyObject *msg = new_of(K_LOG);
    if (msg == NULL) return NULL;
    if (put(msg, K_LOG, 0, PyLong_FromLongLong(ms)) < 0 ||
        put(msg, K_LOG, 1, Py_NewRef(level)) < 0 ||
        put(msg, K_LOG, 2, PyUnicode_Substring(text, tab2 + 1 - base, end - base)) < 0) {
        Py_DECREF(msg);
        return NULL;
    }
    return msg;
}

static int
starts(const char *p, const char *end, const char *prefix, Py_ssize_t n)
{
    return end - p >= n && memcmp(p, prefix, (size_t)n) == 0;
}

/* One line [p, end) of `text`: a new message, or NULL (refused, or an error if set). */
static PyObject *
parse_line(PyObject *text, const char *base, const char *p, const char *end)
{
    switch (end > p ? *p : 0) {
    case 'L':
        if (starts(p, end, "LOG\t", 4)) return parse_log(text, base, p + 4, end);
        break;
    case 'D':
        if (starts(p, end, "DSENSE\t", 7))
            return parse_dict_kind(K_DSENSE, p + 7, end, 6, servo_field);
        break;
    case 'B':
        if (starts(p, end, "BSENSE\t", 7)) return parse_bsense(p + 7, end);
        break;
    case 'M':
        if (starts(p, end, "MSENSE\t", 7))
            return parse_dict_kind(K_MSENSE, p + 7, end, 8, motor_field);
        break;
    case 'S':
        if (starts(p, end, "STATS\t", 6))
            return parse_dict_kind(K_STATS, p + 6, end, 16, stat_field);
        break;
    case 'P':
        if (starts(p, end, "PONG\t", 5)) {
            long long ms;
            if (scan_int(p + 5, end, &ms) != end) return NULL;
            return wrap(K_PONG, PyLong_FromLongLong(ms));
        }
        break;
    }
    return NULL;
}

/* ------------------------------------------------------------------ the module's API */

static PyObject *
decode_block(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 4 || !PyUnicode_Check(args[0]) || !PyList_Check(args[1]) ||
        !PyLong_Check(args[3])) {
        PyErr_SetString(PyExc_TypeError, "decode_block(text: str, out: list, slow, limit: int)");
        return NULL;
    }
    Py_ssize_t limit = PyLong_AsSsize_t(args[3]);
    if (limit == -1 && PyErr_Occurred()) return NULL;
    if (!configured) {
        PyErr_SetString(PyExc_RuntimeError, "_speedups.configure() was not called");
        return NULL;
    }
    PyObject *text = args[0], *out = args[1], *slow = args[2];
    if (!PyUnicode_IS_ASCII(text)) {
        PyErr_SetString(PyExc_ValueError, "decode_block takes ASCII text only");
        return NULL;
    }
    const char *base = (const char *)PyUnicode_DATA(text);
    const char *p = base, *stop = base + PyUnicode_GET_LENGTH(text);
    int blank = 0;
    for (;;) {
        const char *nl = memchr(p, '\n', (size_t)(stop - p));
        const char *end = nl ? nl : stop;
        /* the odd lines are Python's whole: a '\r' (one is the line end's), a checksum to
         * check and strip, or an over-long line to report */
        size_t n = (size_t)(end - p);
        int odd = end - p > limit || memchr(p, '\r', n) || memmem(p, n, "\tCS ", 4);
        PyObject *msg = odd ? NULL : parse_line(text, base, p, end);
        if (msg == NULL) {
            if (PyErr_Occurred()) return NULL;
            PyObject *line = PyUnicode_Substring(text, p - base, end - base);
            if (line == NULL) return NULL;
            msg = PyObject_CallOneArg(slow, line);
            Py_DECREF(line);
            if (msg == NULL) return NULL;
            if (msg == Py_None) blank = 1;
        }
        int rc = PyList_Append(out, msg);
        Py_DECREF(msg);
        if (rc < 0) return NULL;
        if (!nl) break;
        p = nl + 1;
    }
    return PyBool_FromLong(blank);
}

static int
take_kind(int kind, PyObject *cls, const char *const *names)
{
    if (!PyType_Check(cls)) {
        PyErr_SetString(PyExc_TypeError, "configure() takes the message classes");
        return -1;
    }
    Py_INCREF(cls);
    Py_XSETREF(kinds[kind].cls, (PyTypeObject *)cls);
    for (int i = 0; names[i] != NULL; i++) {
        PyObject *d = PyObject_GetAttrString(cls, names[i]);
        if (d == NULL) return -1;
        int ok = Py_IS_TYPE(d, &PyMemberDescr_Type) &&
                 ((PyMemberDescrObject *)d)->d_member->type == T_OBJECT_EX;
        if (ok) kinds[kind].offsets[i] = ((PyMemberDescrObject *)d)->d_member->offset;
        Py_DECREF(d);
        if (!ok) {
            PyErr_Format(PyExc_TypeError, "%s.%s is not an object slot",
                         ((PyTypeObject *)cls)->tp_name, names[i]);
            return -1;
        }
    }
    return 0;
}

static PyObject *
configure(PyObject *self, PyObject *args)
{
    PyObject *log, *pong, *bsense, *msense, *dsense, *dreading, *stats, *by_letter;
    if (!PyArg_ParseTuple(args, "OOOOOOOO!", &log, &pong, &bsense, &msense, &dsense, &dreading,
                          &stats, &PyDict_Type, &by_letter))
        return NULL;
    static const char *const log_f[] = {"board_ms", "level", "message", NULL};
    static const char *const pong_f[] = {"board_ms", NULL};
    static const char *const bs_f[] = {"temperature", "rails", NULL};
    static const char *const ms_f[] = {"motors", NULL};
    static const char *const ds_f[] = {"servos", NULL};
    static const char *const dr_f[] = {"temperature_f", "load", "voltage_mv", "position",
                                       "online", NULL};
    static const char *const st_f[] = {"values", NULL};
    configured = 0;
    if (take_kind(K_LOG, log, log_f) < 0 || take_kind(K_PONG, pong, pong_f) < 0 ||
        take_kind(K_BSENSE, bsense, bs_f) < 0 || take_kind(K_MSENSE, msense, ms_f) < 0 ||
        take_kind(K_DSENSE, dsense, ds_f) < 0 || take_kind(K_DREADING, dreading, dr_f) < 0 ||
        take_kind(K_STATS, stats, st_f) < 0)
        return NULL;
    for (int c = 0; c < 256; c++) Py_CLEAR(levels[c]);
    PyObject *key, *value;
    Py_ssize_t pos = 0;
    while (PyDict_Next(by_letter, &pos, &key, &value)) {
        if (!PyUnicode_Check(key) || PyUnicode_GET_LENGTH(key) != 1 || !PyUnicode_IS_ASCII(key)) {
            PyErr_SetString(PyExc_ValueError, "level letters are one ASCII character each");
            return NULL;
        }
        unsigned char c = ((const unsigned char *)PyUnicode_DATA(key))[0];
        Py_INCREF(value);
        Py_XSETREF(levels[c], value);
    }
    configured = 1;
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"configure", configure, METH_VARARGS,
     "configure(Log, Pong, BoardSensors, MotorSensors, DynamixelSensors, DynamixelReading, "
     "Stats, levels_by_letter): the classes to build and the LogLevel of each letter."},
    {"decode_block", (PyCFunction)(void (*)(void))decode_block, METH_FASTCALL,
     "decode_block(text, out, slow, limit) -> bool: append one result per line of `text` to "
     "`out`, calling slow(line) for every line not on the fast path (a '\\r', a CS field, "
     "over `limit` characters, or not in the strict shape); True if a result was None."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_speedups",
    "The decoder's hot loop in C (optional: the pure Python path gives the same results).", -1,
    methods,
};

PyMODINIT_FUNC
PyInit__speedups(void)
{
    return PyModule_Create(&module);
}
