// Token declarations: RISpec's predeclared tokens plus everything Declare'd so far.
#pragma once

#include <string>
#include <string_view>
#include <unordered_map>

#include "params.h"

namespace reyes {

class DeclTable {
public:
    /// Starts with the predeclared tokens of RISpec 3.2 and the common renderer extensions.
    DeclTable();

    /// Declares (or redeclares) `name`; Declare is global, as RISpec says.
    void declare(const std::string& name, const TypeDecl& decl);
    /// The declaration of `name`. For Option/Attribute tokens pass the option or attribute
    /// name as `ns`: "ns:name" is tried first, then "name".
    const TypeDecl* find(std::string_view name, std::string_view ns = {}) const;

private:
    std::unordered_map<std::string, TypeDecl> decls_;
};

}  // namespace reyes
