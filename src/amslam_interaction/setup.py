from setuptools import find_packages, setup

package_name = 'amslam_interaction'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['checkpoints/*.pt', 'checkpoints/*.json', 'checkpoints/*.npz']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='amslam developers',
    maintainer_email='amslam-dev@users.noreply.github.com',
    description='Subgoal parser, target object parser, object interaction policy and the execution phase.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'execution_node = amslam_interaction.execution_node:main',
            'parser_node = amslam_interaction.parser_node:main',
        ],
    },
)
