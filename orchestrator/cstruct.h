/* The C structs the master shares with Python, each declared once, as a list of its fields.

A struct's list is a macro NAME_FIELDS(F, A) of F(type, name, kind) (one value) and A(type, name, kind, count)
(an array). CSTRUCT_DECLARE makes the typedef from it; CSTRUCT_DESCRIBE its description (every field's name,
offset, kind, count and C type), which a module hands to Python (``describe_structs``), where
``orchestrator.cstructs`` builds the ctypes Structure and checks every offset and the size against it. A field's
kind: p pointer, l long, i int, u unsigned int, z size_t, q long long, d double, S a struct described before
(its type is the struct's name).
*/
#ifndef ORCHESTRATOR_CSTRUCT_H
#define ORCHESTRATOR_CSTRUCT_H

#include <stddef.h>
#include <stdio.h>

typedef struct {
    const char *name;
    size_t offset;
    char kind;
    long count;
    const char *type;
} FieldInfo;

typedef struct {
    const char *name;
    size_t size;
    const FieldInfo *fields;
    size_t n_fields;
} StructInfo;

#define CSTRUCT_FIELD(type, name, kind) type name;
#define CSTRUCT_ARRAY(type, name, kind, count) type name[count];
#define CSTRUCT_DECLARE(Name, FIELDS) typedef struct { FIELDS(CSTRUCT_FIELD, CSTRUCT_ARRAY) } Name;

/* CSTRUCT_OF must name the struct being described when these expand */
#define CSTRUCT_FIELD_INFO(type, name, kind) {#name, offsetof(CSTRUCT_OF, name), kind, 1, #type},
#define CSTRUCT_ARRAY_INFO(type, name, kind, count) {#name, offsetof(CSTRUCT_OF, name), kind, count, #type},
#define CSTRUCT_FIELDS_INFO(FIELDS) FIELDS(CSTRUCT_FIELD_INFO, CSTRUCT_ARRAY_INFO)
#define CSTRUCT_INFO(Name, table) {#Name, sizeof(Name), table, sizeof(table) / sizeof(table[0])}

/* The description as text, one line per struct ("name size") followed by one line per field ("name offset kind
   count type"), into out (size bytes, NUL-terminated when size > 0); returns the length the whole text needs. */
static inline long describe_structs(const StructInfo *structs, size_t n, char *out, long size) {
    long used = 0;
    size_t s, f;
    for (s = 0; s < n; s++) {
        const StructInfo *info = structs + s;
        int w = snprintf(used < size ? out + used : NULL, used < size ? (size_t)(size - used) : 0, "%s %zu\n",
                         info->name, info->size);
        used += w > 0 ? w : 0;
        for (f = 0; f < info->n_fields; f++) {
            const FieldInfo *field = info->fields + f;
            w = snprintf(used < size ? out + used : NULL, used < size ? (size_t)(size - used) : 0,
                         " %s %zu %c %ld %s\n", field->name, field->offset, field->kind, field->count, field->type);
            used += w > 0 ? w : 0;
        }
    }
    return used;
}

#endif
