foreach(case inspect_json inspect_clean clearance tolerance bad_input union_bound fuzz no_overwrite mesh corpus repair_corpus exit_means_clean
             volume_export)
  add_test(NAME cli_${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:surfmend-cli>
                   ${PROJECT_SOURCE_DIR} ${SURFMEND_SHARED_DIR} ${case})
  set_tests_properties(cli_${case} PROPERTIES LABELS cli TIMEOUT 900)
endforeach()

# The engine must never see GL, GLFW or ImGui.
add_test(NAME engine_is_headless
         COMMAND bash -c "! grep -rInE '#[[:space:]]*include[[:space:]]*[<\"](GL/|GLFW/|epoxy/|imgui|backends/)' ${PROJECT_SOURCE_DIR}/engine")
