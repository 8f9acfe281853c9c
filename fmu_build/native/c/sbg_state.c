/* FMU state of SBGMeshNative: the variable values, the mode and time, and the compiled side's snapshot
 * (model state and interface values, entry sbg_get_state). Included by sbg_core.c. */

static const char STATE_MAGIC[8] = {'S', 'B', 'G', 'N', 'A', 'T', '0', '1'};

int sbg_get_state(sbg *s, sbg_state **state) {
    sbg_state *out = *state ? *state : calloc(1, sizeof *out);
    if (!out) return refuse(s, SBG_ERROR, SBG_REFUSAL_CALL, "getFMUstate: out of memory");
    for (int i = 0; i < SBG_N_VARS; i++) {
        free(out->string[i]);
        out->string[i] = s->string[i] ? copy_text(s->string[i]) : NULL;
    }
    out->mode = s->mode;
    out->time = s->time;
    out->start_time = s->start_time;
    memcpy(out->real, s->real, sizeof out->real);
    memcpy(out->integer, s->integer, sizeof out->integer);
    out->has_model = s->f != NULL && (s->mode == M_STEP || s->mode == M_TERMINATED);
    if (out->has_model) {
        int64_t code = 0;
        void *exc = NULL;
        int32_t st = SBG_ENTRY_GET_STATE(&code, &exc, s->d, s->f, s->c, out->snapshot);
        if (st != 0) return lost(s, "sbg_get_state", st);
    }
    *state = out;
    return SBG_OK;
}

int sbg_set_state(sbg *s, const sbg_state *state) {
    if (!state) return refuse(s, SBG_ERROR, SBG_REFUSAL_CALL, "setFMUstate: no state");
    if (s->mode == M_LOST) return refuse(s, SBG_ERROR, SBG_REFUSAL_CALL, "setFMUstate: the instance is lost");
    for (int i = 0; i < SBG_N_VARS; i++) {
        free(s->string[i]);
        s->string[i] = state->string[i] ? copy_text(state->string[i]) : NULL;
    }
    memcpy(s->real, state->real, sizeof s->real);
    memcpy(s->integer, state->integer, sizeof s->integer);
    s->time = state->time;
    s->start_time = state->start_time;
    s->mode = state->mode;
    if (!state->has_model) {
        if (s->mode == M_INSTANTIATED) drop_model(s);
        return SBG_OK;
    }
    int refusal = SBG_VR_REFUSAL >= 0 ? (int)s->integer[SBG_VR_REFUSAL] : 0;
    int status = build_model(s, "setFMUstate:");
    if (status != SBG_OK) return status;
    int64_t code = 0;
    void *exc = NULL;
    int32_t st = SBG_ENTRY_SET_STATE(&code, &exc, s->d, s->f, s->c, (double *)state->snapshot);
    if (st != 0) return lost(s, "sbg_set_state", st);
    if (code != 0) {
        double none[3] = {0.0, 0.0, 0.0};
        return report(s, SBG_ERROR, SBG_REFUSAL_CALL, code, "setFMUstate:", none);
    }
    if (SBG_VR_REFUSAL >= 0) s->integer[SBG_VR_REFUSAL] = refusal;
    return SBG_OK;
}

void sbg_free_state(sbg_state *state) {
    if (!state) return;
    for (int i = 0; i < SBG_N_VARS; i++) free(state->string[i]);
    free(state);
}

size_t sbg_state_size(const sbg_state *state) {
    size_t n = sizeof STATE_MAGIC + 2 * sizeof(int32_t) + 2 * sizeof(double) + sizeof state->real
               + sizeof state->integer + sizeof state->snapshot;
    for (int i = 0; i < SBG_N_VARS; i++) n += sizeof(uint32_t) + (state->string[i] ? strlen(state->string[i]) : 0);
    return n;
}

static void put(char **at, const void *data, size_t n) {
    memcpy(*at, data, n);
    *at += n;
}

int sbg_serialize_state(sbg *s, const sbg_state *state, char *bytes, size_t size) {
    if (!state || !bytes || size < sbg_state_size(state))
        return refuse(s, SBG_ERROR, SBG_REFUSAL_CALL, "serializeFMUstate: a buffer of %zu bytes is needed",
                      state ? sbg_state_size(state) : (size_t)0);
    char *at = bytes;
    int32_t mode = state->mode, has_model = state->has_model;
    put(&at, STATE_MAGIC, sizeof STATE_MAGIC);
    put(&at, &mode, sizeof mode);
    put(&at, &has_model, sizeof has_model);
    put(&at, &state->time, sizeof state->time);
    put(&at, &state->start_time, sizeof state->start_time);
    put(&at, state->real, sizeof state->real);
    put(&at, state->integer, sizeof state->integer);
    put(&at, state->snapshot, sizeof state->snapshot);
    for (int i = 0; i < SBG_N_VARS; i++) {
        uint32_t n = state->string[i] ? (uint32_t)strlen(state->string[i]) : 0;
        put(&at, &n, sizeof n);
        if (n) put(&at, state->string[i], n);
    }
    return SBG_OK;
}

static int take(const char **at, const char *end, void *data, size_t n) {
    if ((size_t)(end - *at) < n) return 0;
    memcpy(data, *at, n);
    *at += n;
    return 1;
}

int sbg_deserialize_state(sbg *s, const char *bytes, size_t size, sbg_state **state) {
    const char *at = bytes, *end = bytes + size;
    char magic[sizeof STATE_MAGIC];
    sbg_state *out = calloc(1, sizeof *out);
    int32_t mode = -1, has_model = 0;
    int ok = out && bytes && take(&at, end, magic, sizeof magic) && memcmp(magic, STATE_MAGIC, sizeof magic) == 0
             && take(&at, end, &mode, sizeof mode) && take(&at, end, &has_model, sizeof has_model)
             && take(&at, end, &out->time, sizeof out->time)
             && take(&at, end, &out->start_time, sizeof out->start_time)
             && take(&at, end, out->real, sizeof out->real) && take(&at, end, out->integer, sizeof out->integer)
             && take(&at, end, out->snapshot, sizeof out->snapshot) && mode >= M_INSTANTIATED && mode <= M_TERMINATED;
    for (int i = 0; ok && i < SBG_N_VARS; i++) {
        uint32_t n = 0;
        ok = take(&at, end, &n, sizeof n) && (size_t)(end - at) >= n;
        if (ok && (SBG_VARIABLES[i].type == SBG_STRING)) {
            out->string[i] = malloc((size_t)n + 1);
            ok = out->string[i] != NULL;
            if (ok) {
                memcpy(out->string[i], at, n);
                out->string[i][n] = '\0';
            }
        }
        at += ok ? n : 0;
    }
    if (!ok || at != end) {
        sbg_free_state(out);
        return refuse(s, SBG_ERROR, SBG_REFUSAL_CALL, "deserializeFMUstate: %zu bytes are not a state of this FMU",
                      size);
    }
    out->mode = mode;
    out->has_model = has_model;
    *state = out;
    return SBG_OK;
}
