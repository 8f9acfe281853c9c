/* FMI plumbing of SBGMeshNative (see sbg_core.h): no physics here. */
#include "sbg_core.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "sbg_model.h"

enum { M_INSTANTIATED, M_INITIALIZATION, M_STEP, M_TERMINATED, M_LOST };
static const char *const MODE_NAMES[] = {"instantiated", "initialization", "step", "terminated", "lost"};

struct sbg {
    char *instance;
    sbg_logger logger;
    void *env;
    int logging;
    char resources[4096];
    int mode;
    double time, start_time;
    double real[SBG_N_VARS];
    int64_t integer[SBG_N_VARS];
    char *string[SBG_N_VARS];
    int warned[SBG_N_VARS];
    double *d;             /* mesh data, as read from its file */
    char loaded[256];      /* its file name */
    double *f;             /* instance block */
    int64_t *c;            /* cell block */
};

struct sbg_state {
    int mode;
    double time, start_time;
    double real[SBG_N_VARS];
    int64_t integer[SBG_N_VARS];
    char *string[SBG_N_VARS];
    int has_model;
    double snapshot[SBG_N_SNAPSHOT];
};

/* numba's helper for np.spacing: the only symbol the compiled object needs besides libm and libc. */
double numba_nextafter(double x, double y) { return nextafter(x, y); }

void sbg_log(sbg *s, int status, const char *category, const char *format, ...) {
    if (!s->logger || (!s->logging && status == SBG_OK)) return;
    char text[2048];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    s->logger(s->env, s->instance, status, category, text);
}

static const char *category_of(int status) {
    static const char *const names[] = {"logAll", "logStatusWarning", "logStatusDiscard", "logStatusError",
                                        "logStatusFatal"};
    return names[status >= 0 && status <= 4 ? status : 4];
}

static int hex_value(char h) {
    if (h >= '0' && h <= '9') return h - '0';
    if (h >= 'a' && h <= 'f') return h - 'a' + 10;
    if (h >= 'A' && h <= 'F') return h - 'A' + 10;
    return -1;
}

int sbg_uri_to_path(const char *uri, char *path, size_t size) {
    if (!uri || strncmp(uri, "file:", 5) != 0) return 1;
    const char *p = uri + 5;
    if (strncmp(p, "//", 2) == 0) { /* an authority: empty or localhost */
        p += 2;
        if (strncmp(p, "localhost", 9) == 0) p += 9;
        if (*p != '/') return 1;
    } else if (*p != '/') {
        return 1;
    }
    size_t n = 0;
    for (; *p; p++) {
        char ch = *p;
        if (ch == '%') {
            int hi = hex_value(p[1]), lo = hi < 0 ? -1 : hex_value(p[2]);
            if (hi < 0 || lo < 0) return 1;
            ch = (char)(hi * 16 + lo);
            p += 2;
            if (ch == '\0') return 1;
        }
        if (n + 1 >= size) return 1;
        path[n++] = ch;
    }
    while (n > 1 && path[n - 1] == '/') n--;
    path[n] = '\0';
    return 0;
}

static char *copy_text(const char *text) {
    size_t n = strlen(text) + 1;
    char *out = malloc(n);
    if (out) memcpy(out, text, n);
    return out;
}

static void start_values(sbg *s) {
    for (int i = 0; i < SBG_N_VARS; i++) {
        const sbg_variable *v = &SBG_VARIABLES[i];
        s->real[i] = v->type == SBG_REAL ? v->start : 0.0;
        s->integer[i] = v->type == SBG_INTEGER ? (int64_t)v->start : 0;
        free(s->string[i]);
        s->string[i] = v->type == SBG_STRING ? copy_text(v->start_string) : NULL;
        s->warned[i] = 0;
    }
}

static void drop_model(sbg *s) {
    free(s->f);
    free(s->c);
    s->f = NULL;
    s->c = NULL;
}

sbg *sbg_new(const char *instance, const char *token, const char *resource_dir, sbg_logger logger, void *env,
             int logging_on) {
    sbg probe = {0};
    probe.instance = (char *)(instance ? instance : "");
    probe.logger = logger;
    probe.env = env;
    probe.logging = 1;
    if (!token || strcmp(token, SBG_TOKEN) != 0) {
        sbg_log(&probe, SBG_ERROR, "logStatusError", "instantiate: the GUID/instantiation token %s%s%s is not this"
                " FMU's %s", token ? "'" : "", token ? token : "(none)", token ? "'" : "", SBG_TOKEN);
        return NULL;
    }
    struct stat info;
    if (!resource_dir || stat(resource_dir, &info) != 0 || !S_ISDIR(info.st_mode)) {
        sbg_log(&probe, SBG_ERROR, "logStatusError", "instantiate: the resource folder '%s' does not exist%s",
                resource_dir ? resource_dir : "(none)", resource_dir ? "" : ": a resource location is required");
        return NULL;
    }
    if (strlen(resource_dir) + 300 > sizeof probe.resources) {
        sbg_log(&probe, SBG_ERROR, "logStatusError", "instantiate: the resource path is too long");
        return NULL;
    }
    sbg *s = calloc(1, sizeof *s);
    if (!s) return NULL;
    s->instance = copy_text(probe.instance);
    s->logger = logger;
    s->env = env;
    s->logging = logging_on;
    strcpy(s->resources, resource_dir);
    s->mode = M_INSTANTIATED;
    start_values(s);
    return s;
}

void sbg_free(sbg *s) {
    if (!s) return;
    drop_model(s);
    free(s->d);
    for (int i = 0; i < SBG_N_VARS; i++) free(s->string[i]);
    free(s->instance);
    free(s);
}

void sbg_set_logging(sbg *s, int on) { s->logging = on; }
int sbg_terminated(const sbg *s) { return s->mode == M_TERMINATED; }
double sbg_time(const sbg *s) { return s->time; }

static int refuse(sbg *s, int status, int refusal, const char *format, ...) {
    char text[2048];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    if (SBG_VR_REFUSAL >= 0) s->integer[SBG_VR_REFUSAL] = refusal;
    sbg_log(s, status, category_of(status), "%s", text);
    return status;
}

static int lost(sbg *s, const char *entry, int32_t status) {
    s->mode = M_LOST;
    return refuse(s, SBG_FATAL, SBG_REFUSAL_CALL, "the compiled entry %s failed (numba status %d): the instance"
                  " is lost", entry, (int)status);
}

/* The message of an entry code: "<what>: <text of the code's format with the details>". */
static int report(sbg *s, int status, int refusal, int64_t code, const char *what, const double *detail) {
    if (code < 0 || code >= SBG_N_CODES) return refuse(s, SBG_FATAL, SBG_REFUSAL_CALL, "%s: unknown code", what);
    char text[1024];
    snprintf(text, sizeof text, SBG_CODES[code].format, detail[0], detail[1], detail[2]);
    return refuse(s, status, refusal, "%s %s", what, text);
}

static int refusal_of(int64_t code) { return code >= 0 && code < SBG_N_CODES ? SBG_CODES[code].refusal : 3; }

/* -- the mesh data and the model ------------------------------------------------------------------------ */
static int load_data(sbg *s) {
    char name[256], path[4400];
    snprintf(name, sizeof name, "%s-%s.bin", s->string[SBG_VR_STIFFNESS_MODEL], s->string[SBG_VR_GTE_MEAN]);
    if (s->d && strcmp(name, s->loaded) == 0) return SBG_OK;
    snprintf(path, sizeof path, "%s/%s", s->resources, name);
    FILE *file = fopen(path, "rb");
    if (!file) return refuse(s, SBG_ERROR, SBG_REFUSAL_PARAMETER, "cannot open the mesh data %s: %s", path,
                             strerror(errno));
    fseek(file, 0, SEEK_END);
    long bytes = ftell(file);
    fseek(file, 0, SEEK_SET);
    double *d = bytes > 0 ? malloc((size_t)bytes) : NULL;
    size_t got = d ? fread(d, 1, (size_t)bytes, file) : 0;
    fclose(file);
    if (!d || got != (size_t)bytes || bytes % 8 != 0 || bytes < 8 * SBG_D_HEADER || d[0] != SBG_FORMAT_VERSION) {
        free(d);
        return refuse(s, SBG_ERROR, SBG_REFUSAL_PARAMETER, "the mesh data %s is not of format %g", path,
                      SBG_FORMAT_VERSION);
    }
    drop_model(s);
    free(s->d);
    s->d = d;
    snprintf(s->loaded, sizeof s->loaded, "%s", name);
    return SBG_OK;
}

static int64_t choice_index(const sbg_variable *v, const char *value) {
    for (int k = 0; k < 4 && SBG_CHOICES[v->choices][k]; k++)
        if (strcmp(SBG_CHOICES[v->choices][k], value) == 0) return k;
    return -1;
}

static const sbg_variable *variable_of_q(int q) {
    for (int i = 0; q >= 0 && i < SBG_N_VARS; i++)
        if (SBG_VARIABLES[i].q == q) return &SBG_VARIABLES[i];
    return NULL;
}

/* The inputs' warnings (a load past the tables' valid torque) once the model is built. */
static void warn_inputs(sbg *s, const char *call) {
    if (!s->logger) return; /* enterInitializationMode's quiet build: the warnings come at its exit */
    const uint32_t inputs[3] = {SBG_VR_T_M, SBG_VR_T_L, SBG_VR_N_S};
    for (int k = 0; k < 3; k++) {
        const sbg_variable *v = &SBG_VARIABLES[inputs[k]];
        int64_t code = 0;
        void *exc = NULL;
        int32_t st = SBG_ENTRY_CHECK_INPUT(&code, &exc, s->d, s->f, s->c, (int64_t)v->q, s->real[inputs[k]]);
        if (st == 0 && code > 0 && code < SBG_N_CODES && SBG_CODES[code].refusal == 0 && !s->warned[inputs[k]]) {
            char what[300];
            snprintf(what, sizeof what, "%s input `%s`", call, v->name);
            report(s, SBG_WARNING, 0, code, what, s->f + SBG_F_DETAIL);
            s->warned[inputs[k]] = 1;
        }
    }
}

/* Build the model from the current values (the entry sbg_init); SBG_OK or the refusal. */
static int build_model(sbg *s, const char *call) {
    int status = load_data(s);
    if (status != SBG_OK) return status;
    if (!s->f) {
        double sizes[2] = {0.0, 0.0};
        int64_t ret = 0;
        void *exc = NULL;
        int32_t st = SBG_ENTRY_SIZES(&ret, &exc, s->d, sizes);
        if (st != 0) return lost(s, "sbg_sizes", st);
        s->f = calloc((size_t)sizes[0], sizeof(double));
        s->c = calloc((size_t)sizes[1] + 1, sizeof(int64_t));
        if (!s->f || !s->c) {
            drop_model(s);
            return refuse(s, SBG_ERROR, SBG_REFUSAL_CALL, "%s: out of memory", call);
        }
    }
    double q[SBG_N_Q] = {0};
    for (int i = 0; i < SBG_N_VARS; i++) {
        const sbg_variable *v = &SBG_VARIABLES[i];
        if (v->q < 0) continue;
        q[v->q] = v->type == SBG_REAL ? s->real[i]
                  : v->type == SBG_INTEGER ? (double)s->integer[i] : (double)choice_index(v, s->string[i]);
    }
    q[SBG_Q_START_TIME] = s->start_time;
    int64_t code = 0;
    void *exc = NULL;
    int32_t st = SBG_ENTRY_INIT(&code, &exc, s->d, s->f, s->c, q);
    if (st != 0) return lost(s, "sbg_init", st);
    if (code != 0) {
        char what[300];
        const sbg_variable *v = variable_of_q((int)s->f[SBG_F_WHICH]);
        snprintf(what, sizeof what, "%s%s%s%s", call, v ? " input `" : "", v ? v->name : "", v ? "`" : "");
        return report(s, SBG_ERROR, refusal_of(code), code, what, s->f + SBG_F_DETAIL);
    }
    warn_inputs(s, call);
    return SBG_OK;
}

/* -- modes ------------------------------------------------------------------------------------------------ */
static int expect_mode(sbg *s, int allowed, const char *call) {
    if (allowed & (1 << s->mode)) return 1;
    refuse(s, SBG_ERROR, SBG_REFUSAL_CALL, "%s is not allowed in %s mode", call, MODE_NAMES[s->mode]);
    return 0;
}

#define IN(m) (1 << (m))

int sbg_setup(sbg *s, double start_time, int has_stop, double stop_time) {
    if (!expect_mode(s, IN(M_INSTANTIATED), "setupExperiment")) return SBG_ERROR;
    if (!isfinite(start_time) || (has_stop && !(stop_time >= start_time)))
        return refuse(s, SBG_ERROR, SBG_REFUSAL_CALL, "setupExperiment: startTime %.17g and stopTime %.17g must be"
                      " finite with stopTime >= startTime", start_time, stop_time);
    s->start_time = s->time = start_time;
    return SBG_OK;
}

int sbg_enter_initialization(sbg *s) {
    if (!expect_mode(s, IN(M_INSTANTIATED), "enterInitializationMode")) return SBG_ERROR;
    s->mode = M_INITIALIZATION;
    s->time = s->start_time;
    sbg_logger quiet = s->logger;
    s->logger = NULL; /* the start values' outputs, if they build: problems are reported at exit */
    build_model(s, "enterInitializationMode");
    s->logger = quiet;
    if (s->mode == M_LOST) return SBG_FATAL;
    return SBG_OK;
}

int sbg_exit_initialization(sbg *s) {
    if (!expect_mode(s, IN(M_INITIALIZATION), "exitInitializationMode")) return SBG_ERROR;
    int status = build_model(s, "exitInitializationMode:");
    if (status != SBG_OK) return status;
    s->mode = M_STEP;
    if (SBG_VR_REFUSAL >= 0) s->integer[SBG_VR_REFUSAL] = 0;
    return SBG_OK;
}

int sbg_terminate(sbg *s) {
    if (!expect_mode(s, IN(M_STEP) | IN(M_INITIALIZATION), "terminate")) return SBG_ERROR;
    s->mode = M_TERMINATED;
    return SBG_OK;
}

int sbg_reset(sbg *s) {
    drop_model(s);
    start_values(s);
    s->mode = M_INSTANTIATED;
    s->time = s->start_time = 0.0;
    return SBG_OK;
}

int sbg_do_step(sbg *s, double current_time, double step_size) {
    if (!expect_mode(s, IN(M_STEP), "doStep")) return SBG_ERROR;
    if (!(isfinite(step_size) && step_size > 0.0))
        return refuse(s, SBG_ERROR, SBG_REFUSAL_CALL, "doStep: communicationStepSize must be finite and > 0, got"
                      " %.17g", step_size);
    double tol = SBG_TIME_RTOL * fmax(fmax(fabs(s->time), fabs(current_time)), step_size);
    if (!(isfinite(current_time) && fabs(current_time - s->time) <= tol))
        return refuse(s, SBG_ERROR, SBG_REFUSAL_CALL, "doStep: currentCommunicationPoint = %.17g s must equal the"
                      " FMU time %.17g s (relative tolerance %g)", current_time, s->time, SBG_TIME_RTOL);
    int64_t code = 0;
    void *exc = NULL;
    int32_t st = SBG_ENTRY_STEP(&code, &exc, s->d, s->f, s->c, s->real[SBG_VR_T_M], s->real[SBG_VR_T_L],
                                s->real[SBG_VR_N_S], step_size);
    if (st != 0) return lost(s, "sbg_step", st);
    if (code != 0) {
        char what[200];
        snprintf(what, sizeof what, "doStep at t = %.17g s, step %.17g s:", current_time, step_size);
        return report(s, SBG_DISCARD, refusal_of(code), code, what, s->f + SBG_F_DETAIL);
    }
    s->time = current_time + step_size;
    if (SBG_VR_REFUSAL >= 0) s->integer[SBG_VR_REFUSAL] = 0;
    return SBG_OK;
}

/* -- values ------------------------------------------------------------------------------------------------ */
static const sbg_variable *variable(sbg *s, uint32_t vr, int type, const char *call) {
    if (vr >= SBG_N_VARS || SBG_VARIABLES[vr].type != type) {
        refuse(s, SBG_ERROR, SBG_REFUSAL_CALL, "%s: value reference %u is not a variable of this type", call, vr);
        return NULL;
    }
    return &SBG_VARIABLES[vr];
}

static double computed(sbg *s, const sbg_variable *v) {
    return s->f && s->mode != M_INSTANTIATED ? s->f[v->out] : 0.0;
}

int sbg_get_real(sbg *s, uint32_t vr, double *value) {
    const sbg_variable *v = variable(s, vr, SBG_REAL, "getReal");
    if (!v) return SBG_ERROR;
    *value = v->out >= 0 ? computed(s, v) : s->real[vr];
    return SBG_OK;
}

int sbg_get_integer(sbg *s, uint32_t vr, int64_t *value) {
    const sbg_variable *v = variable(s, vr, SBG_INTEGER, "getInteger");
    if (!v) return SBG_ERROR;
    *value = v->out >= 0 ? (int64_t)computed(s, v) : s->integer[vr];
    return SBG_OK;
}

int sbg_get_string(sbg *s, uint32_t vr, const char **value) {
    const sbg_variable *v = variable(s, vr, SBG_STRING, "getString");
    if (!v) return SBG_ERROR;
    *value = s->string[vr];
    return SBG_OK;
}

/* Whether a variable may be set now (FMI 2.0 / 3.0 co-simulation: inputs always, fixed parameters
 * before the end of initialization, nothing computed). */
static int settable(sbg *s, const sbg_variable *v, const char *call) {
    if (s->mode == M_TERMINATED || s->mode == M_LOST || v->kind == SBG_KIND_OUTPUT
        || v->kind == SBG_KIND_CALCULATED || (v->kind == SBG_KIND_PARAMETER && s->mode == M_STEP)) {
        refuse(s, SBG_ERROR, SBG_REFUSAL_CALL, "%s: `%s` (%s) cannot be set in %s mode", call, v->name,
               SBG_KIND_NAMES[v->kind], MODE_NAMES[s->mode]);
        return 0;
    }
    return 1;
}

static int check_number(sbg *s, const sbg_variable *v, uint32_t vr, double value, const char *call) {
    const char *kind = SBG_KIND_NAMES[v->kind];
    char what[200];
    snprintf(what, sizeof what, "%s: %s `%s`", call, kind, v->name);
    int refusal = v->kind == SBG_KIND_INPUT ? SBG_REFUSAL_INPUT : SBG_REFUSAL_PARAMETER;
    if (v->constant && value != v->start)
        return refuse(s, SBG_ERROR, refusal, "%s = %.17g: a constant of this build (%.17g); rebuild with sbg build"
                      " --native --%s", what, value, v->start, v->option);
    double detail[3];
    int64_t code = 0;
    void *exc = NULL;
    int32_t st = SBG_ENTRY_CHECK_PARAMETER(&code, &exc, (int64_t)v->q, value, detail);
    if (st != 0) return lost(s, "sbg_check_parameter", st);
    if (code == 0 && v->kind == SBG_KIND_INPUT && s->mode == M_STEP) {
        st = SBG_ENTRY_CHECK_INPUT(&code, &exc, s->d, s->f, s->c, (int64_t)v->q, value);
        if (st != 0) return lost(s, "sbg_check_input", st);
        memcpy(detail, s->f + SBG_F_DETAIL, sizeof detail);
    }
    if (code == 0) return SBG_OK;
    if (SBG_CODES[code].refusal == 0) { /* a warning: accepted */
        if (!s->warned[vr]) report(s, SBG_WARNING, 0, code, what, detail);
        s->warned[vr] = 1;
        return SBG_OK;
    }
    return report(s, SBG_ERROR, refusal, code, what, detail);
}

int sbg_set_real(sbg *s, uint32_t vr, double value) {
    const sbg_variable *v = variable(s, vr, SBG_REAL, "setReal");
    if (!v || !settable(s, v, "setReal")) return SBG_ERROR;
    int status = check_number(s, v, vr, value, "setReal");
    if (status == SBG_OK) s->real[vr] = value;
    return status == SBG_WARNING ? SBG_OK : status;
}

int sbg_set_integer(sbg *s, uint32_t vr, int64_t value) {
    const sbg_variable *v = variable(s, vr, SBG_INTEGER, "setInteger");
    if (!v || !settable(s, v, "setInteger")) return SBG_ERROR;
    int status = check_number(s, v, vr, (double)value, "setInteger");
    if (status == SBG_OK) s->integer[vr] = value;
    return status == SBG_WARNING ? SBG_OK : status;
}

int sbg_set_string(sbg *s, uint32_t vr, const char *value) {
    const sbg_variable *v = variable(s, vr, SBG_STRING, "setString");
    if (!v || !settable(s, v, "setString")) return SBG_ERROR;
    if (!value) return refuse(s, SBG_ERROR, SBG_REFUSAL_CALL, "setString: `%s` = NULL", v->name);
    if (v->constant && strcmp(value, v->start_string) != 0)
        return refuse(s, SBG_ERROR, SBG_REFUSAL_PARAMETER, "setString: parameter `%s` = '%s': a constant of this"
                      " build ('%s'); rebuild with sbg build --native --%s", v->name, value, v->start_string,
                      v->option);
    if (v->choices >= 0 && choice_index(v, value) < 0)
        return refuse(s, SBG_ERROR, SBG_REFUSAL_PARAMETER, "setString: parameter `%s` must be one of %s, got '%s'",
                      v->name, SBG_CHOICE_TEXT[v->choices], value);
    char *copy = copy_text(value);
    if (!copy) return refuse(s, SBG_ERROR, SBG_REFUSAL_CALL, "setString: out of memory");
    free(s->string[vr]);
    s->string[vr] = copy;
    return SBG_OK;
}

#include "sbg_state.c"
