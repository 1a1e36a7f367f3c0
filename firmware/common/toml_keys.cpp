#include "common/toml_keys.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <toml++/toml.h>

namespace varimp {

namespace {

Key number_key(const char *table, const char *name, double *field, int n, std::vector<double> def, double lo, double hi,
               const char *unit, const char *help)
{
    Key k{table, name, Type::Real, lo, hi, unit, help};
    k.real = field;
    k.n = n;
    k.def_real = std::move(def);
    return k;
}

}  // namespace

Key real(const char *table, const char *name, double *field, int n, std::vector<double> def, double lo, double hi,
         const char *unit, const char *help)
{
    return number_key(table, name, field, n, std::move(def), lo, hi, unit, help);
}

Key real_each(const char *table, const char *name, double *field, int n, double def, double lo, double hi,
              const char *unit, const char *help)
{
    Key k = number_key(table, name, field, n, {def}, lo, hi, unit, help);
    k.each = true;
    return k;
}

Key boolean(const char *table, const char *name, bool *field, bool def, const char *help)
{
    Key k{table, name, Type::Boolean, 0, 0, "", help};
    k.boolean = field;
    k.def_boolean = def;
    return k;
}

Key text(const char *table, const char *name, std::string *field, const char *def, const char *help)
{
    Key k{table, name, Type::Text, 0, 0, "", help};
    k.text = field;
    k.def_text = def;
    return k;
}

Key given_by(Key k, bool *given)
{
    k.given = given;
    return k;
}

void apply_defaults(std::vector<Key> &keys)
{
    for (Key &k : keys) {
        switch (k.type) {
        case Type::Real:
            for (int i = 0; i < k.n; ++i) k.real[i] = k.def_real[k.def_real.size() == 1 ? 0 : static_cast<size_t>(i)];
            break;
        case Type::Integer: k.set_integer(k.def_integer); break;
        case Type::Choice: k.set_choice(k.def_choice); break;
        case Type::Text: *k.text = k.def_text; break;
        case Type::Boolean: *k.boolean = k.def_boolean; break;
        }
    }
}

namespace {

std::string at(const toml::node &n) { return ":" + std::to_string(n.source().begin.line); }

bool read_key(const std::string &file, const Key &k, const toml::node &v, std::string &error)
{
    const std::string where = file + at(v) + ": " + k.table + "." + k.name;
    auto number = [&](const toml::node &x, double &out) {
        if (x.is_floating_point())
            out = *x.value<double>();
        else if (x.is_integer())
            out = static_cast<double>(*x.value<int64_t>());
        else
            return false;
        return true;
    };
    auto in_range = [&](double x, const std::string &what) {
        if (!std::isfinite(x) || x < k.lo || x > k.hi) {
            char buf[160];
            std::snprintf(buf, sizeof buf, ": %s%g is outside [%g, %g]%s%s", what.c_str(), x, k.lo, k.hi,
                          *k.unit ? " " : "", k.unit);
            error = where + buf;
            return false;
        }
        return true;
    };
    switch (k.type) {
    case Type::Boolean:
        if (!v.is_boolean()) {
            error = where + ": must be true or false";
            return false;
        }
        *k.boolean = *v.value<bool>();
        return true;
    case Type::Text:
        if (!v.is_string() || v.value<std::string>()->empty()) {
            error = where + ": must be a non-empty quoted string";
            return false;
        }
        *k.text = *v.value<std::string>();
        return true;
    case Type::Choice:
        if (!v.is_string() || !k.set_choice(*v.value<std::string>())) {
            error = where + ": must be one of " + k.choices + " (a quoted string)";
            return false;
        }
        return true;
    case Type::Integer: {
        if (!v.is_integer()) {
            error = where + ": must be an integer";
            return false;
        }
        const double x = static_cast<double>(*v.value<int64_t>());
        if (!in_range(x, "")) return false;
        k.set_integer(static_cast<long>(x));
        return true;
    }
    case Type::Real:
        if (k.n == 1 || k.each) {
            double x;
            if (!number(v, x)) {
                error = where + ": must be a number";
                return false;
            }
            if (!in_range(x, "")) return false;
            for (int i = 0; i < k.n; ++i) k.real[i] = x;
        } else {
            const toml::array *a = v.as_array();
            if (!a || static_cast<int>(a->size()) != k.n) {
                error = where + ": must be an array of " + std::to_string(k.n) + " numbers";
                return false;
            }
            double tmp[64];
            if (k.n > 64) {
                error = where + ": array keys hold at most 64 values";
                return false;
            }
            for (int i = 0; i < k.n; ++i) {
                if (!number(*a->get(static_cast<size_t>(i)), tmp[i])) {
                    error = where + "[" + std::to_string(i) + "]: must be a number";
                    return false;
                }
                if (!in_range(tmp[i], "[" + std::to_string(i) + "] = ")) return false;
            }
            for (int i = 0; i < k.n; ++i) k.real[i] = tmp[i];
        }
        return true;
    }
    return false;
}

bool walk(const std::string &file, const toml::table &tbl, const std::string &prefix, std::vector<Key> &ks,
          std::vector<std::string> &tables, std::string &error)
{
    for (auto &&[name, node] : tbl) {
        const std::string key(name.str());
        if (node.is_table()) {
            const std::string sub = prefix.empty() ? key : prefix + "." + key;
            bool known = false;
            for (const Key &k : ks) known = known || sub == k.table;
            if (!known) {
                error = file + at(node) + ": unknown table [" + sub + "]";
                return false;
            }
            tables.push_back(sub);
            if (!walk(file, *node.as_table(), sub, ks, tables, error)) return false;
            continue;
        }
        if (prefix.empty()) {
            error = file + at(node) + ": '" + key + "' must be inside a table (e.g. [scene])";
            return false;
        }
        const Key *match = nullptr;
        for (const Key &k : ks)
            if (prefix == k.table && key == k.name) match = &k;
        if (!match) {
            error = file + at(node) + ": unknown key " + prefix + "." + key;
            return false;
        }
        if (!read_key(file, *match, node, error)) return false;
        if (match->given) *match->given = true;  // any type of key
    }
    return true;
}

// Shortest text that reads back as the same double.
std::string number_text(double x)
{
    char buf[40];
    for (int digits = 6; digits <= 17; ++digits) {
        std::snprintf(buf, sizeof buf, "%.*g", digits, x);
        if (std::strtod(buf, nullptr) == x) break;
    }
    return buf;
}

// A TOML string for any text (quotes, backslashes, control characters escaped): toml++'s own formatter.
std::string quoted(const std::string &text)
{
    std::ostringstream out;
    out << toml::toml_formatter{toml::value<std::string>(text), toml::format_flags::none};  // "..." always
    return out.str();
}

std::string value_text(const Key &k)
{
    switch (k.type) {
    case Type::Boolean: return *k.boolean ? "true" : "false";
    case Type::Choice: return quoted(k.get_choice());
    case Type::Text: return quoted(*k.text);
    case Type::Integer: return std::to_string(k.get_integer());
    case Type::Real:
        if (k.n == 1 || k.each) return number_text(*k.real);
        std::string out = "[";
        for (int i = 0; i < k.n; ++i) out += (i ? ", " : "") + number_text(k.real[i]);
        return out + "]";
    }
    return "";
}

}  // namespace

bool load_keys(const std::string &path, std::vector<Key> &keys, std::vector<std::string> &tables, std::string &error)
{
    std::string text;
    if (!read_text_file(path, text, error)) return false;
    return load_keys_text(text, path, keys, tables, error);
}

bool load_keys_text(const std::string &text, const std::string &name, std::vector<Key> &keys,
                    std::vector<std::string> &tables, std::string &error)
{
    toml::table tbl;
    try {
        tbl = toml::parse(text, name);
    } catch (const toml::parse_error &e) {
        const auto &b = e.source().begin;
        error = name + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) + ": " +
                std::string(e.description());
        return false;
    }
    return walk(name, tbl, "", keys, tables, error);
}

bool read_text_file(const std::string &path, std::string &text, std::string &error)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        error = path + ": cannot open the file";
        return false;
    }
    std::ostringstream all;
    all << in.rdbuf();
    if (in.bad()) {
        error = path + ": read error";
        return false;
    }
    text = all.str();
    return true;
}

std::string keys_help(const std::vector<Key> &keys)
{
    std::ostringstream out;
    std::string table;
    for (const Key &k : keys) {
        if (table != k.table) out << "[" << (table = k.table) << "]\n";
        out << "  " << k.name << " = " << value_text(k);
        if (k.type == Type::Real || k.type == Type::Integer) out << "   range [" << k.lo << ", " << k.hi << "]";
        if (k.type == Type::Choice) out << "   one of " << k.choices;
        if (*k.unit) out << " " << k.unit;
        out << "\n      " << k.help << "\n";
    }
    return out.str();
}

std::string keys_toml(const std::vector<Key> &keys, const std::function<bool(const Key &)> &skip)
{
    std::ostringstream out;
    std::string table;
    for (const Key &k : keys) {
        if (skip && skip(k)) continue;
        if (table != k.table) out << "[" << (table = k.table) << "]\n";
        out << k.name << " = " << value_text(k) << "\n";
    }
    return out.str();
}

}  // namespace varimp
