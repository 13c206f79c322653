# One library target per layer; a layer links only to the layers before it:
#   util -> geometry -> features -> scene -> place -> db -> estimators
#        -> {tracking, mapping, recovery} (siblings) -> io -> export
#        -> eval / synth -> report -> app
add_subdirectory(util)
add_subdirectory(geometry)
add_subdirectory(features)
add_subdirectory(scene)
add_subdirectory(place)
add_subdirectory(db)
add_subdirectory(estimators)
add_subdirectory(tracking)
add_subdirectory(mapping)
add_subdirectory(recovery)
add_subdirectory(io)
add_subdirectory(export)
add_subdirectory(eval)
add_subdirectory(synth)
add_subdirectory(report)
add_subdirectory(app)
