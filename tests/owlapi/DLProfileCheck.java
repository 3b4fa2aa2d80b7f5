import java.io.File;
import java.util.ArrayList;
import java.util.HashMap;
import java.util.List;
import java.util.Map;
import java.util.Set;
import java.util.TreeSet;

import javax.xml.parsers.DocumentBuilderFactory;

import org.semanticweb.owlapi.apibinding.OWLManager;
import org.semanticweb.owlapi.model.IRI;
import org.semanticweb.owlapi.model.MissingImportHandlingStrategy;
import org.semanticweb.owlapi.model.OWLOntology;
import org.semanticweb.owlapi.model.OWLOntologyCreationException;
import org.semanticweb.owlapi.model.OWLOntologyIRIMapper;
import org.semanticweb.owlapi.model.OWLOntologyLoaderConfiguration;
import org.semanticweb.owlapi.model.OWLOntologyManager;
import org.semanticweb.owlapi.model.OWLRuntimeException;
import org.semanticweb.owlapi.profiles.OWL2DLProfile;
import org.semanticweb.owlapi.profiles.OWLProfileReport;
import org.semanticweb.owlapi.profiles.OWLProfileViolation;
import org.semanticweb.owlapi.io.FileDocumentSource;
import org.w3c.dom.Element;
import org.w3c.dom.NodeList;

/**
 * OWL 2 DL profile check of ontology files, offline.
 *
 * <p>Usage: {@code java DLProfileCheck CATALOG FILE...}. Imports are resolved only through the
 * Protégé catalog ({@code <uri name="IRI" uri="file"/>}); an import it does not map is an error,
 * never a download. Each file is loaded with its import closure in a fresh manager and checked.
 *
 * <p>Prints one line per violation, {@code FILE: VIOLATION}. Exit status: 0 in profile,
 * 1 violations, 2 a file or import could not be loaded, 64 bad usage.
 */
public final class DLProfileCheck {

    /** Where unmapped imports are sent: a file that does not exist, so loading fails locally. */
    private static final String UNRESOLVED = "file:///nonexistent/scenekg-unresolved-import/";

    private DLProfileCheck() {}

    public static void main(String[] args) throws Exception {
        if (args.length < 2) {
            System.err.println("usage: java DLProfileCheck CATALOG FILE...");
            System.exit(64);
        }
        File catalog = new File(args[0]);
        Map<IRI, IRI> mapping = readCatalog(catalog);
        int violations = 0;
        for (int i = 1; i < args.length; i++) {
            File file = new File(args[i]);
            List<String> lines = new ArrayList<>();
            int axioms;
            try {
                axioms = check(file, mapping, lines);
            } catch (OWLOntologyCreationException | OWLRuntimeException e) {
                // UnloadableImportException escapes the Turtle parser as a runtime exception.
                System.out.println(file + ": cannot load: " + firstLine(e.getMessage()));
                System.exit(2);
                return;
            }
            for (String line : lines) {
                System.out.println(file + ": " + line);
            }
            if (lines.isEmpty()) {
                System.out.println(file + ": in the OWL 2 DL profile (" + axioms
                        + " axioms with imports)");
            }
            violations += lines.size();
        }
        System.exit(violations == 0 ? 0 : 1);
    }

    private static String firstLine(String message) {
        String text = message == null ? "" : message.trim();
        int newline = text.indexOf('\n');
        return newline < 0 ? text : text.substring(0, newline);
    }

    /** The catalog's {@code uri} entries, relative paths resolved against its folder. */
    static Map<IRI, IRI> readCatalog(File catalog) throws Exception {
        DocumentBuilderFactory factory = DocumentBuilderFactory.newInstance();
        factory.setNamespaceAware(true);
        // The catalog names no DTD; refuse to fetch one if it ever does.
        factory.setFeature("http://apache.org/xml/features/nonvalidating/load-external-dtd", false);
        NodeList entries = factory.newDocumentBuilder().parse(catalog).getElementsByTagNameNS("*", "uri");
        Map<IRI, IRI> mapping = new HashMap<>();
        File base = catalog.getAbsoluteFile().getParentFile();
        for (int i = 0; i < entries.getLength(); i++) {
            Element entry = (Element) entries.item(i);
            File target = new File(base, entry.getAttribute("uri"));
            mapping.put(IRI.create(entry.getAttribute("name")), IRI.create(target.toURI()));
        }
        return mapping;
    }

    /**
     * Adds the profile violations of one file (with its imports) to {@code lines}, sorted and
     * de-duplicated; returns the number of axioms checked, so an empty parse is visible.
     */
    static int check(File file, Map<IRI, IRI> mapping, List<String> lines)
            throws OWLOntologyCreationException {
        OWLOntology ontology = load(file, mapping);
        OWLProfileReport report = new OWL2DLProfile().checkOntology(ontology);
        Set<String> sorted = new TreeSet<>();
        for (OWLProfileViolation violation : report.getViolations()) {
            sorted.add(violation.getClass().getSimpleName() + ": " + violation.toString().trim());
        }
        lines.addAll(sorted);
        return ontology.importsClosure().mapToInt(OWLOntology::getAxiomCount).sum();
    }

    /** Loads one file in a fresh manager; imports only through the catalog mapping. */
    static OWLOntology load(File file, Map<IRI, IRI> mapping) throws OWLOntologyCreationException {
        OWLOntologyManager manager = OWLManager.createOWLOntologyManager();
        List<IRI> unresolved = new ArrayList<>();
        // Replace the default mappers: the fallback would use the import IRI itself (network).
        manager.getIRIMappers().clear();
        manager.getIRIMappers().add((OWLOntologyIRIMapper) iri -> {
            IRI local = mapping.get(iri);
            if (local != null) {
                return local;
            }
            unresolved.add(iri);
            return IRI.create(UNRESOLVED + iri.toString().replaceAll("[^A-Za-z0-9._-]", "_"));
        });
        OWLOntologyLoaderConfiguration config = new OWLOntologyLoaderConfiguration()
                .setMissingImportHandlingStrategy(MissingImportHandlingStrategy.THROW_EXCEPTION);
        try {
            return manager.loadOntologyFromOntologyDocument(new FileDocumentSource(file), config);
        } catch (OWLOntologyCreationException | OWLRuntimeException e) {
            if (!unresolved.isEmpty()) {
                throw new OWLOntologyCreationException(
                        "import(s) not mapped by the catalog (never fetched): " + unresolved, e);
            }
            throw e;
        }
    }
}
