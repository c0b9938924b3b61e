# Parameter names found, and the prefixes (namespaces) among them.

string[] names
string[] prefixes
