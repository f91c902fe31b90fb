/* The plant FMU as a C host uses it: dlopen the library from the unpacked FMU, run
 * instantiate -> setup -> initialise -> 1000 steps -> terminate -> free, and check the numbers
 * and the error handling. `cargo xtask test` builds it with -Wall -Wextra -Werror and runs it
 * under valgrind. It compiles on its own from the repository root:
 *
 *     gcc -std=c11 -Iinclude tests/c/test_plant.c -o test_plant -ldl -lm
 *
 * plant_variables.h beside it (GUIDs, value references) is written by `cargo xtask fmu` from the
 * FMUs' own modelDescription.xml and committed; a test checks it is current.
 *
 * usage: test_plant <unpacked-plant-fmu> [<unpacked-controller-fmu>]
 * With the controller it also checks that two different FMUs loaded globally into one process
 * each run their own model.
 * Prints one line per failed check and closes with "N passed, M failed". */

#define _POSIX_C_SOURCE 200809L

#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "aquafmu_fmi2.h"
#include "plant_variables.h"

/* Still-water surge damping of the FMU's own table (read_still_water): a*u + b*u*|u| = X at
 * terminal speed. */
static double damping_a, damping_b;
#define THRUST_X 1.0
#define STEP 0.05
#define STEPS 1000

#define FMI2_FUNCTIONS(X)                                                                        \
    X(GetTypesPlatform) X(GetVersion) X(SetDebugLogging) X(Instantiate) X(FreeInstance)          \
    X(SetupExperiment) X(EnterInitializationMode) X(ExitInitializationMode) X(Terminate)         \
    X(Reset) X(GetReal) X(GetInteger) X(GetBoolean) X(GetString) X(SetReal) X(SetInteger)        \
    X(SetBoolean) X(SetString) X(GetFMUstate) X(SetFMUstate) X(FreeFMUstate)                    \
    X(SerializedFMUstateSize) X(SerializeFMUstate) X(DeSerializeFMUstate)                        \
    X(GetDirectionalDerivative) X(SetRealInputDerivatives) X(GetRealOutputDerivatives)           \
    X(DoStep) X(CancelStep) X(GetStatus) X(GetRealStatus) X(GetIntegerStatus)                    \
    X(GetBooleanStatus) X(GetStringStatus)

/* One pointer per function, typed from the generated header's declaration. */
typedef struct {
#define DECLARE(name) __typeof__(fmi2##name) *name;
    FMI2_FUNCTIONS(DECLARE)
#undef DECLARE
} Api;

static int passed, failed;

static void check(int ok, const char *what) {
    if (ok) {
        passed++;
    } else {
        failed++;
        printf("FAIL: %s\n", what);
    }
}

static char last_message[2048];
static int error_messages;

/* A real variadic logger: formats the FMU's "%s" message like any importer would. */
static void logger(fmi2ComponentEnvironment environment, fmi2String instance_name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list args;
    va_start(args, message);
    vsnprintf(last_message, sizeof last_message, message, args);
    va_end(args);
    if (status >= fmi2Error) {
        error_messages++;
    }
    (void)environment;
    (void)instance_name;
    (void)category;
}

static int load(void *library, Api *api) {
    int missing = 0;
#define LOAD(name)                                                                               \
    {                                                                                            \
        void *symbol = dlsym(library, "fmi2" #name);                                             \
        memcpy(&api->name, &symbol, sizeof symbol);                                              \
        if (!symbol) {                                                                           \
            printf("missing symbol fmi2%s\n", #name);                                            \
            missing++;                                                                           \
        }                                                                                        \
    }
    FMI2_FUNCTIONS(LOAD)
#undef LOAD
    return missing;
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
static char resource_uri[4096];

static fmi2Component instantiate(const Api *api, const char *name) {
    return api->Instantiate(name, fmi2CoSimulation, AQUAFMU_PLANT_GUID, resource_uri, &callbacks, fmi2False,
                            fmi2False);
}

/* Setup (stop time 50 s), initialise with the surge thrust set during initialisation. */
static int initialise(const Api *api, fmi2Component c, double thrust) {
    const fmi2ValueReference tau_x = VR_TAU_X;
    return api->SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, STEP * STEPS) == fmi2OK &&
           api->EnterInitializationMode(c) == fmi2OK && api->SetReal(c, &tau_x, 1, &thrust) == fmi2OK &&
           api->ExitInitializationMode(c) == fmi2OK;
}

static double get(const Api *api, fmi2Component c, fmi2ValueReference vr) {
    double value = NAN;
    if (api->GetReal(c, &vr, 1, &value) != fmi2OK) {
        return NAN;
    }
    return value;
}

/* Steps n times from step index `from`; returns 1 when every step returned fmi2OK. */
static int run(const Api *api, fmi2Component c, int from, int n) {
    for (int i = from; i < from + n; i++) {
        if (api->DoStep(c, i * STEP, STEP, fmi2True) != fmi2OK) {
            return 0;
        }
    }
    return 1;
}

/* The call returns fmi2Error and the FMU logged an error message naming the problem. */
static void check_error(fmi2Status status, const char *expected_text, const char *what) {
    char description[2400];
    snprintf(description, sizeof description, "%s returns fmi2Error", what);
    check(status == fmi2Error, description);
    snprintf(description, sizeof description, "%s logs an error mentioning \"%s\" (got \"%s\")", what, expected_text,
             last_message);
    check(error_messages > 0 && strstr(last_message, expected_text) != NULL, description);
}

#define EXPECT_ERROR(call, expected_text, what)                                                  \
    do {                                                                                         \
        error_messages = 0;                                                                      \
        last_message[0] = '\0';                                                                  \
        check_error((call), (expected_text), (what));                                            \
    } while (0)

static void test_run(const Api *api) {
    fmi2Component c = instantiate(api, "plant");
    check(c != NULL, "fmi2Instantiate returns an instance");
    if (!c) {
        return;
    }
    check(initialise(api, c, THRUST_X), "setup and initialisation succeed");
    check(run(api, c, 0, STEPS), "1000 steps of 0.05 s succeed");

    double u = get(api, c, VR_U), v = get(api, c, VR_V), r = get(api, c, VR_R), x = get(api, c, VR_X);
    double expected = (-damping_a + sqrt(damping_a * damping_a + 4.0 * damping_b * THRUST_X)) / (2.0 * damping_b);
    printf("terminal surge speed %.6f m/s, analytic %.6f m/s (a = %g, b = %g, X = %g N)\n", u, expected, damping_a,
           damping_b, THRUST_X);
    check(fabs(u - expected) < 0.01 * expected, "terminal surge speed within 1 % of the root of a*u + b*u^2 = X");
    check(fabs(v) < 1e-9 && fabs(r) < 1e-9, "pure surge thrust causes no sway or yaw");
    check(x > expected * (STEP * STEPS - 10.0) && x < expected * STEP * STEPS, "distance travelled fits the speed");
    double applied = get(api, c, VR_TAU_APPLIED_X), hydro = get(api, c, VR_F_HYDRO_X);
    check(fabs(applied - THRUST_X) < 1e-9, "the propellers deliver the unsaturated 1 N");
    check(fabs(applied + hydro) < 0.01 * THRUST_X, "at terminal speed the hydrodynamic force balances the thrust");

    double time = NAN;
    check(api->GetRealStatus(c, fmi2LastSuccessfulTime, &time) == fmi2OK && fabs(time - STEP * STEPS) < 1e-9,
          "fmi2LastSuccessfulTime is the stop time");
    EXPECT_ERROR(api->DoStep(c, STEP * STEPS, STEP, fmi2True), "stopTime", "a step beyond the stop time");
    check(api->Reset(c) == fmi2OK && initialise(api, c, THRUST_X) && run(api, c, 0, 1), "reset recovers from the error");
    check(api->Terminate(c) == fmi2OK, "fmi2Terminate");
    api->FreeInstance(c);
}

static void test_errors(const Api *api) {
    check(api->Instantiate("plant", fmi2CoSimulation, "{00000000-0000-0000-0000-000000000000}", resource_uri,
                           &callbacks, fmi2False, fmi2False) == NULL,
          "a foreign GUID is refused");
    check(strstr(last_message, "GUID") != NULL, "the refusal names the GUID");

    fmi2Component c = instantiate(api, "errors");
    if (!c) {
        check(0, "instantiate for the error cases");
        return;
    }
    const fmi2ValueReference tau_x = VR_TAU_X, mass = VR_MASS, unknown = 99999;
    double value = 0.0, nan = NAN;

    EXPECT_ERROR(api->DoStep(c, 0.0, STEP, fmi2True), "fmi2DoStep", "fmi2DoStep before initialisation");

    check(api->Reset(c) == fmi2OK && initialise(api, c, 0.0), "reset and initialise");
    EXPECT_ERROR(api->GetReal(c, &unknown, 1, &value), "99999", "an unknown value reference");

    check(api->Reset(c) == fmi2OK && initialise(api, c, 0.0), "reset and initialise");
    EXPECT_ERROR(api->SetReal(c, &tau_x, 1, NULL), "NULL", "a NULL value array");

    check(api->Reset(c) == fmi2OK && initialise(api, c, 0.0), "reset and initialise");
    EXPECT_ERROR(api->SetReal(c, &tau_x, 1, &nan), "finite", "a NaN input");

    check(api->Reset(c) == fmi2OK && initialise(api, c, 0.0), "reset and initialise");
    value = 7.0;
    EXPECT_ERROR(api->SetReal(c, &mass, 1, &value), "mass", "setting the fixed parameter mass after initialisation");
    check(get(api, c, VR_MASS) != 7.0, "the rejected mass was not applied");

    check(api->Reset(c) == fmi2OK, "reset");
    check(api->GetReal(c, NULL, 0, NULL) == fmi2Error, "values cannot be read before initialisation");
    api->FreeInstance(c);
    api->FreeInstance(NULL);
}

static int same_speed_after(const Api *api, fmi2Component c, int from, double expected) {
    double u;
    if (!run(api, c, from, 100)) {
        return 0;
    }
    u = get(api, c, VR_U);
    return memcmp(&u, &expected, sizeof u) == 0;
}

static void test_state(const Api *api) {
    fmi2Component c = instantiate(api, "state"), other = instantiate(api, "restored");
    if (!c || !other || !initialise(api, c, THRUST_X) || !run(api, c, 0, 100)) {
        check(0, "prepare the FMU-state test");
        api->FreeInstance(c);
        api->FreeInstance(other);
        return;
    }
    fmi2FMUstate state = NULL, copy = NULL;
    check(api->GetFMUstate(c, &state) == fmi2OK && state != NULL, "fmi2GetFMUstate");
    check(run(api, c, 100, 100), "continue 100 steps");
    double reference = get(api, c, VR_U);
    check(api->SetFMUstate(c, state) == fmi2OK, "fmi2SetFMUstate");
    check(same_speed_after(api, c, 100, reference), "the restored run continues bit-identically");

    size_t size = 0;
    check(api->SerializedFMUstateSize(c, state, &size) == fmi2OK && size > 0, "fmi2SerializedFMUstateSize");
    fmi2Byte *bytes = malloc(size);
    check(bytes && api->SerializeFMUstate(c, state, bytes, size) == fmi2OK, "fmi2SerializeFMUstate");
    check(bytes && api->DeSerializeFMUstate(other, bytes, size, &copy) == fmi2OK && copy != NULL,
          "fmi2DeSerializeFMUstate in another instance");
    check(copy && api->SetFMUstate(other, copy) == fmi2OK, "the other instance takes the state");
    check(same_speed_after(api, other, 100, reference), "the other instance continues bit-identically");
    free(bytes);

    check(api->FreeFMUstate(c, &state) == fmi2OK && state == NULL, "fmi2FreeFMUstate");
    check(api->FreeFMUstate(other, &copy) == fmi2OK, "fmi2FreeFMUstate of the copy");
    check(api->FreeFMUstate(c, &state) == fmi2OK, "fmi2FreeFMUstate(NULL) is a no-op");
    api->FreeInstance(c);
    api->FreeInstance(other);
}

static void test_two_instances(const Api *api) {
    fmi2Component pushed = instantiate(api, "pushed"), idle = instantiate(api, "idle");
    int ok = pushed && idle && initialise(api, pushed, THRUST_X) && initialise(api, idle, 0.0);
    for (int i = 0; ok && i < 100; i++) {
        ok = api->DoStep(pushed, i * STEP, STEP, fmi2True) == fmi2OK && api->DoStep(idle, i * STEP, STEP, fmi2True) == fmi2OK;
    }
    check(ok, "two instances step interleaved");
    check(get(api, pushed, VR_U) > 0.1 && get(api, idle, VR_U) == 0.0, "two instances stay independent");
    api->FreeInstance(pushed);
    api->FreeInstance(idle);
}

#ifdef AQUAFMU_CONTROLLER_GUID
/* Both libraries are loaded RTLD_GLOBAL, the plant first: were any symbol the exports call
 * internally interposable, the controller's fmi2Instantiate would reach the plant's model and
 * refuse the controller's GUID. */
static void test_two_fmus_in_one_process(const char *plant_library_path, const char *controller_dir) {
    char library_path[4096], uri[4096];
    snprintf(library_path, sizeof library_path, "%s/binaries/linux64/aquafmu_controller.so", controller_dir);
    snprintf(uri, sizeof uri, "file://%s/resources", controller_dir);
    void *plant = dlopen(plant_library_path, RTLD_NOW | RTLD_GLOBAL);
    void *controller = dlopen(library_path, RTLD_NOW | RTLD_GLOBAL);
    check(plant && controller, "the plant and the controller load together");
    if (plant && controller) {
        Api plant_api, controller_api;
        check(load(plant, &plant_api) == 0 && load(controller, &controller_api) == 0, "both resolve all 34 functions");
        fmi2Component c = controller_api.Instantiate("controller", fmi2CoSimulation, AQUAFMU_CONTROLLER_GUID, uri,
                                                     &callbacks, fmi2False, fmi2False);
        fmi2Component p = plant_api.Instantiate("plant", fmi2CoSimulation, AQUAFMU_PLANT_GUID, resource_uri,
                                                &callbacks, fmi2False, fmi2False);
        check(c != NULL && p != NULL, "each library instantiates its own model");
        check(controller_api.Instantiate("x", fmi2CoSimulation, AQUAFMU_PLANT_GUID, uri, &callbacks, fmi2False,
                                         fmi2False) == NULL,
              "the controller library refuses the plant's GUID");
        controller_api.FreeInstance(c);
        plant_api.FreeInstance(p);
    }
    if (controller) {
        dlclose(controller);
    }
    if (plant) {
        dlclose(plant);
    }
}
#endif

/* The still-water surge fit of the unpacked FMU's resources/damping_table.json: the first "a"
 * and "b" after "surge" (the table is sorted by cross-flow speed, still water first). */
static int read_still_water(const char *fmu_dir, double *a, double *b) {
    char path[4096];
    snprintf(path, sizeof path, "%s/resources/damping_table.json", fmu_dir);
    FILE *file = fopen(path, "rb");
    if (!file) {
        return -1;
    }
    static char text[1 << 16];
    size_t n = fread(text, 1, sizeof text - 1, file);
    fclose(file);
    text[n] = '\0';
    const char *surge = strstr(text, "\"surge\"");
    const char *pa = surge ? strstr(surge, "\"a\":") : NULL;
    const char *pb = surge ? strstr(surge, "\"b\":") : NULL;
    if (!pa || !pb) {
        return -1;
    }
    *a = strtod(pa + 4, NULL);
    *b = strtod(pb + 4, NULL);
    return 0;
}

int main(int argc, char **argv) {
    if (argc != 2 && argc != 3) {
        fprintf(stderr, "usage: %s <unpacked-plant-fmu> [<unpacked-controller-fmu>]\n", argv[0]);
        return 2;
    }
    char library_path[4096];
    snprintf(library_path, sizeof library_path, "%s/binaries/linux64/aquafmu_plant.so", argv[1]);
    snprintf(resource_uri, sizeof resource_uri, "file://%s/resources", argv[1]);
    check(read_still_water(argv[1], &damping_a, &damping_b) == 0 && damping_b > 0.0,
          "the damping table in resources/ gives the still-water fit");

    void *library = dlopen(library_path, RTLD_NOW | RTLD_LOCAL);
    check(library != NULL, "dlopen the plant library");
    if (!library) {
        printf("%s\n", dlerror());
    } else {
        Api api;
        check(load(library, &api) == 0, "all 34 fmi2 functions resolve");
        check(strcmp(api.GetTypesPlatform(), "default") == 0, "fmi2GetTypesPlatform is \"default\"");
        check(strcmp(api.GetVersion(), "2.0") == 0, "fmi2GetVersion is \"2.0\"");
        test_run(&api);
        test_errors(&api);
        test_state(&api);
        test_two_instances(&api);
        dlclose(library);
    }
#ifdef AQUAFMU_CONTROLLER_GUID
    check(argc == 3, "the unpacked controller FMU is given");
    if (argc == 3) {
        test_two_fmus_in_one_process(library_path, argv[2]);
    }
#endif
    printf("%d passed, %d failed\n", passed, failed);
    return failed ? 1 : 0;
}
