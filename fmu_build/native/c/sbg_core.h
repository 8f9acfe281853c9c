/* The FMI plumbing shared by the FMI 2.0 and FMI 3.0 wrappers of SBGMeshNative: variable values,
 * modes, resource location, the calls into the compiled entries, FMU state. No equation, no table
 * and no step logic: every number the model computes comes from the compiled object.
 *
 * Status values are those of FMI 2.0 and FMI 3.0 alike: 0 OK, 1 Warning, 2 Discard, 3 Error, 4 Fatal.
 * The generated header sbg_model.h (written by fmu_build.native.build) holds the variable table,
 * the message table of the entries' codes and the entries' symbol names. */
#ifndef SBG_CORE_H
#define SBG_CORE_H

#include <stddef.h>
#include <stdint.h>

enum { SBG_OK = 0, SBG_WARNING = 1, SBG_DISCARD = 2, SBG_ERROR = 3, SBG_FATAL = 4 };
enum { SBG_REAL = 0, SBG_INTEGER = 1, SBG_STRING = 2 };

typedef void (*sbg_logger)(void *env, const char *instance, int status, const char *category,
                           const char *message);

typedef struct sbg sbg;

/* RFC 8089 file URI (file:/p, file:///p, file://localhost/p, percent-encoded) -> local path; 0 on success. */
int sbg_uri_to_path(const char *uri, char *path, size_t size);

sbg *sbg_new(const char *instance, const char *token, const char *resource_dir, sbg_logger logger, void *env,
             int logging_on);
void sbg_free(sbg *s);
void sbg_set_logging(sbg *s, int on);
int sbg_setup(sbg *s, double start_time, int has_stop, double stop_time);
int sbg_enter_initialization(sbg *s);
int sbg_exit_initialization(sbg *s);
int sbg_do_step(sbg *s, double current_time, double step_size);
int sbg_terminate(sbg *s);
int sbg_reset(sbg *s);
int sbg_terminated(const sbg *s);
double sbg_time(const sbg *s);

/* Value access by value reference; `type` is SBG_REAL, SBG_INTEGER or SBG_STRING. */
int sbg_get_real(sbg *s, uint32_t vr, double *value);
int sbg_set_real(sbg *s, uint32_t vr, double value);
int sbg_get_integer(sbg *s, uint32_t vr, int64_t *value);
int sbg_set_integer(sbg *s, uint32_t vr, int64_t value);
int sbg_get_string(sbg *s, uint32_t vr, const char **value);
int sbg_set_string(sbg *s, uint32_t vr, const char *value);

/* FMU state: an opaque copy; serialized as bytes. */
typedef struct sbg_state sbg_state;
int sbg_get_state(sbg *s, sbg_state **state);
int sbg_set_state(sbg *s, const sbg_state *state);
void sbg_free_state(sbg_state *state);
size_t sbg_state_size(const sbg_state *state);
int sbg_serialize_state(sbg *s, const sbg_state *state, char *bytes, size_t size);
int sbg_deserialize_state(sbg *s, const char *bytes, size_t size, sbg_state **state);

/* A message through the instance's logger (printf format). */
void sbg_log(sbg *s, int status, const char *category, const char *format, ...);

#endif
