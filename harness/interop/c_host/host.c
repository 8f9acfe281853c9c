/* A minimal non-Python FMI 2.0 co-simulation host, as OMSimulator or Dymola load an FMU: dlopen the
 * FMU's binary, instantiate, set start values and inputs, step, print outputs, free, dlclose.
 *
 *   host UNZIPDIR MODEL_IDENTIFIER GUID STEPS STEP [r:VR=VALUE | s:VR=TEXT | o:VR] ...
 *
 * r: sets a Real and s: a String (value reference VR) before initialization; o: adds an output.
 * Prints one line per step: the time, then each output (%.17g). Exit status 1 on any non-OK call.
 * Built with gcc and the FMI 2.0 headers that fmpy ships (fmpy/c-code). */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define MAX_VARS 64

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%s] status %d %s: ", instance ? instance : "", (int)status, category ? category : "");
    vfprintf(stderr, message, args);
    fprintf(stderr, "\n");
    va_end(args);
}

static void *symbol(void *library, const char *name) {
    void *address = dlsym(library, name);
    if (!address) {
        fprintf(stderr, "host: %s not found: %s\n", name, dlerror());
        exit(1);
    }
    return address;
}

static void check(fmi2Status status, const char *call) {
    if (status != fmi2OK) {
        fprintf(stderr, "host: %s returned status %d\n", call, (int)status);
        exit(1);
    }
}

int main(int argc, char **argv) {
    if (argc < 6) {
        fprintf(stderr, "usage: %s UNZIPDIR MODEL_IDENTIFIER GUID STEPS STEP [r:VR=VALUE|s:VR=TEXT|o:VR]...\n",
                argv[0]);
        return 2;
    }
    setvbuf(stdout, NULL, _IOLBF, 0);
    const char *unzipdir = argv[1], *identifier = argv[2], *guid = argv[3];
    long steps = strtol(argv[4], NULL, 10);
    double step = strtod(argv[5], NULL);

    char path[4096], resources[4096];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", unzipdir, identifier);
    snprintf(resources, sizeof resources, "file://%s/resources", unzipdir);
    void *library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "host: dlopen failed: %s\n", dlerror());
        return 1;
    }
    fmi2InstantiateTYPE *instantiate = (fmi2InstantiateTYPE *)symbol(library, "fmi2Instantiate");
    fmi2SetupExperimentTYPE *setup = (fmi2SetupExperimentTYPE *)symbol(library, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE *enter =
        (fmi2EnterInitializationModeTYPE *)symbol(library, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE *exit_init =
        (fmi2ExitInitializationModeTYPE *)symbol(library, "fmi2ExitInitializationMode");
    fmi2SetRealTYPE *set_real = (fmi2SetRealTYPE *)symbol(library, "fmi2SetReal");
    fmi2SetStringTYPE *set_string = (fmi2SetStringTYPE *)symbol(library, "fmi2SetString");
    fmi2GetRealTYPE *get_real = (fmi2GetRealTYPE *)symbol(library, "fmi2GetReal");
    fmi2DoStepTYPE *do_step = (fmi2DoStepTYPE *)symbol(library, "fmi2DoStep");
    fmi2TerminateTYPE *terminate = (fmi2TerminateTYPE *)symbol(library, "fmi2Terminate");
    fmi2FreeInstanceTYPE *free_instance = (fmi2FreeInstanceTYPE *)symbol(library, "fmi2FreeInstance");

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("c_host", fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2False);
    if (!c) {
        fprintf(stderr, "host: fmi2Instantiate returned NULL\n");
        return 1;
    }
    check(setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment");
    check(enter(c), "fmi2EnterInitializationMode");

    fmi2ValueReference outputs[MAX_VARS];
    size_t n_outputs = 0;
    for (int i = 6; i < argc; i++) {
        const char *arg = argv[i];
        char *rest;
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(arg + 2, &rest, 10);
        if (arg[0] == 'o' && n_outputs < MAX_VARS) {
            outputs[n_outputs++] = vr;
        } else if (arg[0] == 'r' && *rest == '=') {
            fmi2Real value = strtod(rest + 1, NULL);
            check(set_real(c, &vr, 1, &value), "fmi2SetReal");
        } else if (arg[0] == 's' && *rest == '=') {
            fmi2String value = rest + 1;
            check(set_string(c, &vr, 1, &value), "fmi2SetString");
        } else {
            fprintf(stderr, "host: bad argument %s\n", arg);
            return 2;
        }
    }
    check(exit_init(c), "fmi2ExitInitializationMode");

    fmi2Real values[MAX_VARS];
    for (long k = 0; k < steps; k++) {
        check(do_step(c, k * step, step, fmi2True), "fmi2DoStep");
        check(get_real(c, outputs, n_outputs, values), "fmi2GetReal");
        printf("%.17g", (k + 1) * step);
        for (size_t j = 0; j < n_outputs; j++) printf(" %.17g", values[j]);
        printf("\n");
    }
    check(terminate(c), "fmi2Terminate");
    free_instance(c);
    dlclose(library);
    /* A normal exit: the process's exit handlers run (fmu_build/teardown.py keeps pythonfmu's from
     * touching the interpreter it started, which is not finalised). */
    return 0;
}
