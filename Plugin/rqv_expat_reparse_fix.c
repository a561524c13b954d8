/*
 * rqv_expat_reparse_fix: an LD_PRELOAD library that gives every expat parser the parsing it had before
 * "reparse deferral" (expat 2.6.0, CVE-2023-52425), which Debian 12 backported into expat 2.5.0-1+deb12u1
 * and later.
 *
 * Why: VTK 9.2 (ParaView 5.11's VTK) reads VTK XML files and in-memory XML with appended data by
 * feeding expat chunks and relying on the start-element callbacks having fired for the bytes fed so
 * far; with reparse deferral they may not have, and vtkXMLDataParser fails with "not well-formed
 * (invalid token)" (VTK issue 19258; VTK 9.3.1 disables the deferral in vtkXMLParser itself). On this
 * machine that breaks every .vtu/.vtp/.vtm written in VTK's default (appended) mode, and, in parallel
 * ParaView, every data exchange that serialises datasets as XML: vtkRedistributeDataSetFilter (the
 * RedistributeDataSet filter, and the render view's redistribution for ordered compositing of volumes)
 * then drops the pieces of every rank but one, without failing.
 *
 * How: XML_ParserCreate and XML_ParserCreateNS are wrapped; each new parser gets
 * XML_SetReparseDeferralEnabled(parser, XML_FALSE). Nothing else changes. Built only where expat has
 * that function (Plugin/CMakeLists.txt); ./rqv pvpython, ./rqv paraview and the ParaView tests preload it.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <expat.h>

typedef XML_Parser (*create_fn)(const XML_Char*);
typedef XML_Parser (*create_ns_fn)(const XML_Char*, XML_Char);

static XML_Parser without_deferral(XML_Parser parser)
{
  if (parser)
    XML_SetReparseDeferralEnabled(parser, XML_FALSE);
  return parser;
}

XML_Parser XML_ParserCreate(const XML_Char* encoding)
{
  static create_fn real = 0;
  if (!real)
    real = (create_fn)dlsym(RTLD_NEXT, "XML_ParserCreate");
  return real ? without_deferral(real(encoding)) : 0;
}

XML_Parser XML_ParserCreateNS(const XML_Char* encoding, XML_Char separator)
{
  static create_ns_fn real = 0;
  if (!real)
    real = (create_ns_fn)dlsym(RTLD_NEXT, "XML_ParserCreateNS");
  return real ? without_deferral(real(encoding, separator)) : 0;
}
