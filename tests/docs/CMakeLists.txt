# tests/docs: the design notes the code cites (docs/DESIGN.md, docs/epos4-facts.md) are in the
# repository and have the sections cited; nothing points outside it for reference material.
add_test(NAME docs.citations_resolve
         COMMAND ${HIP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_citations.py ${PROJECT_SOURCE_DIR})
