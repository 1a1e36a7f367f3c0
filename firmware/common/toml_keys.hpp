// Configuration files in TOML where every key is declared once (tools/varimp_tools/declared/, generated into a
// key table), with its type, default (set by apply_defaults), range, unit and meaning: the loader refuses
// unknown tables and keys,
// wrong types, values out of range and malformed TOML with FILE:LINE: table.key: what; the same table
// prints the help and the resolved file. Used by the plant's scenes and the controller's config.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace varimp {

enum class Type { Real, Integer, Boolean, Choice, Text };

struct Key {
    Key(const char *t, const char *nm, Type ty, double l, double h, const char *u, const char *hp)
        : table(t), name(nm), type(ty), lo(l), hi(h), unit(u), help(hp)
    {}
    const char *table, *name;
    Type type;
    double lo, hi;
    const char *unit, *help;
    double *real = nullptr;
    int n = 1;                              // Real: array length (1: a scalar)
    bool each = false;                      // Real: one TOML number, written to all n fields
    std::function<void(long)> set_integer;  // Integer: the bound field, of any integral or enum type
    std::function<long()> get_integer;
    bool *boolean = nullptr;
    std::string *text = nullptr;
    const char *choices = nullptr;                        // "a|b|c"
    std::function<bool(const std::string &)> set_choice;  // false: not one of choices
    std::function<std::string()> get_choice;
    bool *given = nullptr;  // set when the file holds the key
    // the declared default: def_real (n values, or 1 for all n), def_integer, def_boolean, def_text, def_choice
    std::vector<double> def_real;
    long def_integer = 0;
    bool def_boolean = false;
    std::string def_text, def_choice;
};

// The constructors the generated key tables call (varimp_tools.config_keys): each key with its declared default.

// A choice key bound to a field of any enum or integral type E: values maps each name to the value it sets;
// choices ("a|b|c") is how help and errors list them; def is the default's name.
template <class E>
Key choice(const char *table, const char *name, E *field, const char *def, const char *choices,
           std::vector<std::pair<const char *, E>> values, const char *help)
{
    Key k{table, name, Type::Choice, 0, 0, "", help};
    k.choices = choices;
    k.set_choice = [field, values](const std::string &s) {
        for (const auto &v : values)
            if (s == v.first) {
                *field = v.second;
                return true;
            }
        return false;
    };
    k.get_choice = [field, values] {
        for (const auto &v : values)
            if (*field == v.second) return std::string(v.first);
        return std::string("?");
    };
    k.def_choice = def;
    return k;
}

// An integer key bound to a field of any integral or enum type T, with its default.
template <class T>
Key integer(const char *table, const char *name, T *field, long def, double lo, double hi, const char *help)
{
    Key k{table, name, Type::Integer, lo, hi, "", help};
    k.set_integer = [field](long v) { *field = static_cast<T>(v); };
    k.get_integer = [field] { return static_cast<long>(*field); };
    k.def_integer = def;
    return k;
}

// A real key: def holds n values (an array key), or one for all n.
Key real(const char *table, const char *name, double *field, int n, std::vector<double> def, double lo, double hi,
         const char *unit, const char *help);
// One TOML number written to each of n fields (a per-axis parameter the file sets for all axes).
Key real_each(const char *table, const char *name, double *field, int n, double def, double lo, double hi,
              const char *unit, const char *help);
Key boolean(const char *table, const char *name, bool *field, bool def, const char *help);
Key text(const char *table, const char *name, std::string *field, const char *def, const char *help);
// The key with *given set when a file holds it (the field's default is then not what applies).
Key given_by(Key k, bool *given);
// Every field to its declared default.
void apply_defaults(std::vector<Key> &keys);

// Parses path and reads every key it holds into the bound fields; tables receives the tables seen
// (for the caller's own cross-checks). On error the message names the file, line and key; fields of
// keys read before the error may have changed, so callers bind to a copy and commit on success.
bool load_keys(const std::string &path, std::vector<Key> &keys, std::vector<std::string> &tables, std::string &error);
// The same for TOML text already in memory; name stands for the file in messages.
bool load_keys_text(const std::string &text, const std::string &name, std::vector<Key> &keys,
                    std::vector<std::string> &tables, std::string &error);
// Reads a whole file; false with "PATH: cannot open the file" (or a read error) otherwise.
bool read_text_file(const std::string &path, std::string &text, std::string &error);
// Every key: [table], name = default, range or choices, unit, and what it means.
std::string keys_help(const std::vector<Key> &keys);
// The keys' current values as TOML, leaving out those skip() says.
std::string keys_toml(const std::vector<Key> &keys, const std::function<bool(const Key &)> &skip);

}  // namespace varimp
